"""One budget for every analysis method: a deadline, a memory ceiling, a state count.

Every method that may run long receives a :class:`Budget` and polls it
cooperatively (the C state-space kernel through its check-in callback), so a
caller gets its answer, or an honest "not decided", within about the time it
allowed.  A budget is also where a signal handler leaves word that the user
wants to stop (:meth:`Budget.cancel`): the running method returns what it has,
and the report that follows marks the rest unknown.

Examples
--------
>>> b = Budget(timeout=10, max_states=1000)
>>> b.exhausted() is None
True
>>> b.cancel("SIGTERM")
>>> b.exhausted()
'SIGTERM'
>>> Budget(max_memory="2G").max_memory
2147483648
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from petrikit.core.limits import resident_bytes
from petrikit.errors import BudgetExhausted

__all__ = ["Budget", "BudgetExhausted", "parse_size"]


_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def parse_size(text: str | int) -> int:
    """``"512M"``, ``"2G"``, ``"1500000000"`` -> bytes (``ValueError`` when malformed)."""
    if isinstance(text, int):
        if text <= 0:
            raise ValueError(f"a memory size must be positive, got {text}")
        return text
    s = text.strip().upper().removesuffix("IB").removesuffix("B")
    unit = s[-1:] if s[-1:].isalpha() else ""
    number = s[: len(s) - len(unit)].strip()
    try:
        value = float(number)
    except ValueError:
        raise ValueError(f"not a memory size: {text!r} (write e.g. 512M or 2G)") from None
    if unit not in _UNITS or not 0 < value < float("inf"):
        raise ValueError(f"not a memory size: {text!r} (write e.g. 512M or 2G)")
    size = int(value * _UNITS[unit])
    if size < 1:
        raise ValueError(f"not a memory size: {text!r} is less than one byte (write e.g. "
                         "512M or 2G)")
    return size


@dataclass
class Budget:
    """Limits shared by the methods of one analysis.

    ``timeout`` is in seconds from the budget's creation, ``max_memory`` the
    resident size of the whole process in bytes (or a size such as ``"4G"``),
    ``max_states`` the most states one exploration may store, ``jobs`` the most
    worker processes the portfolio runs at once (None: every core; 1: one technique
    after another, in this process).  ``None`` means no limit of that kind.
    """

    timeout: float | None = None
    max_memory: int | str | None = None
    max_states: int | None = None
    started: float = field(default_factory=time.monotonic)
    cancelled: str | None = None
    jobs: int | None = None

    def __post_init__(self) -> None:
        if self.timeout is not None and not self.timeout > 0:
            raise ValueError(f"timeout must be positive, got {self.timeout!r}")
        if self.max_memory is not None:
            self.max_memory = parse_size(self.max_memory)
            if resident_bytes() is None:
                raise ValueError(
                    "a memory budget cannot be kept here: this platform does not tell a "
                    "process's resident memory (petrikit reads /proc on Linux and uses "
                    "psutil elsewhere; pip install psutil)")
        if self.max_states is not None and (isinstance(self.max_states, bool)
                                            or self.max_states < 1):
            raise ValueError(f"max_states must be a whole number >= 1, got {self.max_states!r}")
        if self.jobs is not None and (isinstance(self.jobs, bool) or not isinstance(
                self.jobs, int) or self.jobs < 1):
            raise ValueError(f"jobs must be a whole number >= 1, got {self.jobs!r}")

    @property
    def deadline(self) -> float | None:
        return None if self.timeout is None else self.started + self.timeout

    def remaining(self) -> float | None:
        """Seconds left (never below zero), or None without a deadline."""
        d = self.deadline
        return None if d is None else max(0.0, d - time.monotonic())

    def elapsed(self) -> float:
        return time.monotonic() - self.started

    def cancel(self, reason: str = "interrupted") -> None:
        """Ask every method polling this budget to stop (safe in a signal handler)."""
        self.cancelled = reason

    def exhausted(self) -> str | None:
        """Why the methods must stop now (``"timeout"``, ``"memory"``, a signal), or None."""
        if self.cancelled is not None:
            return self.cancelled
        d = self.deadline
        if d is not None and time.monotonic() >= d:
            return "timeout"
        if self.max_memory is not None and (resident_bytes() or 0) > int(self.max_memory):
            return "memory"
        return None

    def check(self) -> None:
        """Raise :class:`BudgetExhausted` when the budget is spent."""
        why = self.exhausted()
        if why is not None:
            raise BudgetExhausted(why)

    def slice(self, fraction: float, at_most: float | None = None) -> Budget:
        """A budget for one method: ``fraction`` of the time left (and no more than
        ``at_most`` seconds, which also caps a budget without a deadline), the same
        other limits.  Cancelling the parent is seen by the slice.
        """
        left = self.remaining()
        share = None if left is None else max(left * fraction, 1e-3)
        if at_most is not None:
            share = at_most if share is None else min(share, at_most)
        child = _Slice(timeout=share, max_memory=self.max_memory, max_states=self.max_states,
                       jobs=self.jobs)
        child.parent = self
        return child


class _Slice(Budget):
    parent: Budget | None = None

    def exhausted(self) -> str | None:
        if self.parent is not None:
            why = self.parent.exhausted()
            if why is not None:
                return why
        return super().exhausted()

