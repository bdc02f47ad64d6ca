"""The formal engine: no I/O, no pydantic."""
