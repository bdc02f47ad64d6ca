"""The keyboard demo's results laid out as the thesis's Table 5.1, beside the thesis's own.

Table 5.1 has, per speed, a column for the TPN and for the trajectory replay at high and
low stiffness (R-HS, R-LS), and rows for the inter-event time error and the execution
delay.  Its "mean IETE" cannot be the mean of the signed IETEs, which add up to the last
event's ETE and so average near zero, while the thesis's are 24-78 ms with σ of the same
size: it is the mean of ``|IETE|``, and σ the spread of ``|IETE|``.  The hand's delay
pools the three fingers' symbols.

>>> runs = [{"method": "tpn", "speed": 1.0, "iete_abs_mean": 10.0, "iete_abs_std": 8.0,
...          "pooled_delays": {"arm": {"mean": 0.003, "std": 0.005},
...                            "hand": {"mean": 0.004, "std": 0.002}}}]
>>> table = table_5_1(runs)
>>> table["columns"], table["rows"]["arm mean ED"], table["thesis"]["arm mean ED"]
(['TPN x1'], [3.0], [15.6])
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["HAND", "METHODS", "THESIS", "table_5_1"]

HAND = {"finger1": "hand", "finger2": "hand", "finger3": "hand"}
"""Components pooled as the thesis's "hand"."""

METHODS = {"tpn": "TPN", "tpn-compensated": "TPN-C", "tpn-observed": "TPN-O",
           "replay-high": "R-HS", "replay-low": "R-LS"}
"""The demo's methods and their names in the table (TPN-C, with delay compensation, and
TPN-O, observing the keyboard's offset, are petrikit's, not the thesis's)."""

# Table 5.1 of the thesis, ms, by (method, speed): mean and std |IETE|, arm and hand ED
THESIS: dict[tuple[str, float], tuple[float | None, ...]] = {
    ("TPN", 1.0): (78.4, 66.7, 15.6, 4.1, -6.2, 10.0),
    ("R-HS", 1.0): (52.8, 47.7, None, None, None, None),
    ("R-LS", 1.0): (77.8, 50.7, None, None, None, None),
    ("TPN", 2.0): (39.5, 28.0, 12.1, 3.8, 3.7, 2.8),
    ("R-HS", 2.0): (25.3, 27.7, None, None, None, None),
    ("R-LS", 2.0): (48.7, 46.9, None, None, None, None),
    ("TPN", 3.0): (28.4, 21.7, 33.0, 57.3, 10.0, 5.1),
    ("R-HS", 3.0): (24.0, 25.1, None, None, None, None),
    ("R-LS", 3.0): (39.7, 42.9, None, None, None, None),
}
ROWS = ("mean |IETE|", "std |IETE|", "arm mean ED", "arm std ED", "hand mean ED",
        "hand std ED")


def _ours(run: Mapping[str, Any]) -> list[float | None]:
    pooled = run.get("pooled_delays") or {}

    def ms(part: str, stat: str) -> float | None:
        return round(1000 * pooled[part][stat], 1) if part in pooled else None

    return [round(run["iete_abs_mean"], 1), round(run["iete_abs_std"], 1),
            ms("arm", "mean"), ms("arm", "std"), ms("hand", "mean"), ms("hand", "std")]


def table_5_1(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Columns ``"TPN x1"``, ``"R-HS x1"``, ... in speed order, then method order;
    ``rows`` our figures (ms) and ``thesis`` the thesis's, ``None`` where it has none."""
    order = list(METHODS)
    chosen = sorted((r for r in runs if r["method"] in METHODS),
                    key=lambda r: (r["speed"], order.index(r["method"])))
    columns = [f"{METHODS[r['method']]} x{r['speed']:g}" for r in chosen]
    ours = [_ours(r) for r in chosen]
    thesis = [list(THESIS.get((METHODS[r["method"]], float(r["speed"])), (None,) * 6))
              for r in chosen]
    return {"columns": columns,
            "rows": {name: [col[i] for col in ours] for i, name in enumerate(ROWS)},
            "thesis": {name: [col[i] for col in thesis] for i, name in enumerate(ROWS)}}
