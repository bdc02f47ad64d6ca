"""Bundled example nets and scenarios that run without any input file."""

from petrikit.demos.plant import PLANT_EVENTS, plant_net

__all__ = ["PLANT_EVENTS", "plant_net"]
