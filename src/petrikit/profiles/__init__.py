"""Profiles: conventions built on the general engine (the task Petri net)."""
