"""How often each structural reduction rule fires on a folder of MCC models.

    python benchmarks/reduction_rules.py ../shared/mcc/dev

One batch per model and property file (the queries of one examination, reduced
together as ``mcc`` reduces them), and one for ``EF deadlock`` (ReachabilityDeadlock).
A ``-COL-`` model is reduced as its unfolding.  Prints, per rule, in how many
batches it removed something, and how many places and transitions in all.
"""

from __future__ import annotations

import collections
import pathlib
import sys

from petrikit.analysis.query import parse_query
from petrikit.analysis.reduction import RULES, for_queries
from petrikit.analysis.unfolding import unfold
from petrikit.io.pnml import load_pnml
from petrikit.io.properties import load_properties


def main(root: str) -> int:
    batches = reduced = 0
    fired: collections.Counter[str] = collections.Counter()
    places: collections.Counter[str] = collections.Counter()
    transitions: collections.Counter[str] = collections.Counter()
    for folder in sorted(pathlib.Path(root).iterdir()):
        if not (folder / "model.pnml").exists():
            continue
        net = load_pnml(folder / "model.pnml", ids=True)
        unfolding = None
        if not net.is_plain:
            unfolding = unfold(net)
            net = unfolding.net
        asked = [[parse_query("EF deadlock", net)]]
        for xml in sorted(folder.glob("*.xml")):
            asked.append(load_properties(xml, net, skip_unsupported=True, unfolding=unfolding,
                                         ltl="LTL" in xml.name))
        for queries in asked:
            if not queries:
                continue
            batches += 1
            r = for_queries(net, queries)
            reduced += r.changed
            for rule in RULES:
                p, t = r.removed.get(rule, [0, 0])
                if p or t:
                    fired[rule] += 1
                    places[rule] += p
                    transitions[rule] += t
    print(f"{batches} batches, {reduced} reduced")
    for rule in RULES:
        print(f"{rule:24} {fired[rule]:4} batches  {places[rule]:6} places  "
              f"{transitions[rule]:6} transitions")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "../shared/mcc/dev"))
