"""StateSpace on decision diagrams, as the contest asks it (``petrikit.mcc.run``, 60 s
each), on instances of 10^8 to 10^47 markings whose counts are known: Kanban(N) and
FMS(N) (Ciardo's published counts), Philosophers(N) (3^N), and SharedMemory(N) (the
development set's colored model made N processes long; N = 10 is checked against the
explicit kernel by ``benchmarks/test_bench_symbolic.py``, the others are reported).

    python benchmarks/symbolic_families.py [SECONDS]
"""

from __future__ import annotations

import pathlib
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from nets import kanban
from scaled_models import scaled

from petrikit.dsl import load_net
from petrikit.io.pnml import save_pnml
from petrikit.mcc import run

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEV = ROOT.parent / "shared" / "mcc" / "dev"

KNOWN = [("Kanban", 8, 133_865_325), ("Kanban", 10, 1_005_927_208),
         ("Kanban", 20, 805_422_366_595), ("FMS", 10, 2_501_413_200),
         ("FMS", 20, 6_029_168_852_784), ("Philosophers", 20, 3**20),
         ("Philosophers", 100, 3**100), ("Philosophers", 1000, 3**1000),
         ("SharedMemory", 10, 1_830_519), ("SharedMemory", 20, None),
         ("SharedMemory", 25, None), ("SharedMemory", 30, None)]


def _write(family: str, n: int, folder: pathlib.Path) -> None:
    if family == "Kanban":
        save_pnml(kanban(n), folder / "model.pnml")
    elif family in ("FMS", "Philosophers"):
        name = "fms" if family == "FMS" else "philosophers"
        save_pnml(load_net(ROOT / "examples" / f"{name}.pn", defines={"N": n}),
                  folder / "model.pnml")
    else:
        (folder / "model.pnml").write_text(scaled(DEV / "SharedMemory-COL-000005", n))


def main(seconds: float = 60.0) -> int:
    wrong = 0
    for family, n, states in KNOWN:
        if family == "SharedMemory" and not DEV.is_dir():
            continue
        with tempfile.TemporaryDirectory() as tmp:
            folder = pathlib.Path(tmp)
            _write(family, n, folder)
            started = time.perf_counter()
            out = run(folder, "StateSpace", timeout=seconds)
            spent = time.perf_counter() - started
        line = out.lines[0]
        got = int(line.split()[2]) if line.startswith("STATE_SPACE STATES") else None
        verdict = "unknown" if got is None else "?" if states is None else \
            "exact" if got == states else "WRONG"
        wrong += verdict == "WRONG"
        print(f"{family}({n}): {verdict:8s} {spent:6.1f} s  {line[:90]}")
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main(float(sys.argv[1]) if len(sys.argv) > 1 else 60.0))
