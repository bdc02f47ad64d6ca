"""Run every MCC examination on a folder of models and compare with ``expected.txt``.

    python benchmarks/mcc_devset.py ../shared/mcc/dev 60
    python benchmarks/mcc_devset.py ../shared/mcc/dev 10 CTLCardinality,LTLFireability
    PETRIKIT_JOBS=1 python benchmarks/mcc_devset.py ../shared/mcc/dev 10   # one job

Prints one line per model and examination (answered / asked, seconds), then per
examination the totals, and every answer that differs from the contest's (an
answer to a formula the contest has no consensus for is counted, not checked).
Exits 1 if any answer is wrong.
"""

from __future__ import annotations

import os
import pathlib
import sys
import time

from petrikit import mcc


def _expected(folder: pathlib.Path) -> dict[str, str]:
    out = {}
    for line in (folder / "expected.txt").read_text().splitlines():
        w = line.split()
        if w and w[0] == "FORMULA":
            out[w[1]] = w[2]
        elif w and w[0] == "STATE_SPACE":
            out["STATE_SPACE " + w[1]] = w[2]
    return out


def main(root: str, timeout: float, exams: tuple[str, ...] = mcc.EXAMINATIONS) -> int:
    totals: dict[str, list[float]] = {}
    wrong = []
    for folder in sorted(p for p in pathlib.Path(root).iterdir() if p.is_dir()):
        expected = _expected(folder)
        for exam in exams:
            started = time.perf_counter()
            jobs = int(os.environ["PETRIKIT_JOBS"]) if os.environ.get("PETRIKIT_JOBS") else None
            outcome = mcc.run(folder, exam, timeout=timeout, jobs=jobs)
            seconds = time.perf_counter() - started
            asked = (16 if exam in mcc.PROPERTY_FILES else
                     4 if exam == "StateSpace" else 1)
            got = 0
            for line in outcome.lines:
                w = line.split()
                if w[0] in ("FORMULA", "STATE_SPACE"):
                    key = w[1] if w[0] == "FORMULA" else "STATE_SPACE " + w[1]
                    got += 1
                    if key in expected and expected[key] != w[2]:
                        wrong.append((folder.name, line, expected.get(key)))
            t = totals.setdefault(exam, [0, 0, 0.0])
            t[0] += got
            t[1] += asked
            t[2] = max(t[2], seconds)
            print(f"{folder.name:30} {exam:24} {got:3} / {asked:2}  {seconds:6.1f} s", flush=True)
    print()
    for exam, (got, asked, slowest) in totals.items():
        print(f"{exam:24} {int(got):4} / {int(asked):4} answered, slowest {slowest:.1f} s")
    print(f"wrong answers: {len(wrong)}")
    for w in wrong:
        print("  WRONG", *w)
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "../shared/mcc/dev",
                  float(sys.argv[2]) if len(sys.argv) > 2 else 60.0,
                  tuple(sys.argv[3].split(",")) if len(sys.argv) > 3 else mcc.EXAMINATIONS))
