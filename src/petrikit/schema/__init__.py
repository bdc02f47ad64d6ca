"""pydantic models at the edges: files and options users hand to petrikit."""

from petrikit.schema.events import EventRecord, read_events

__all__ = ["EventRecord", "read_events"]
