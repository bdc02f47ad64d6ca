"""The numpy engine against a tiny dict-based reference engine, step by step."""

from __future__ import annotations

from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule
from strategies import plain_nets

from petrikit import enabled, fire


class ReferenceEngine:
    """Markings as {place: count}; arcs as {transition: {place: weight}}."""

    def __init__(self, net):
        self.pre = {t.name: {} for t in net.transitions}
        self.post = {t.name: {} for t in net.transitions}
        for a in net.arcs:
            (self.pre if a.kind == "input" else self.post)[a.transition][a.place] = a.weight
        self.marking = {p.name: p.initial for p in net.places}

    def enabled(self):
        return [t for t, ins in self.pre.items()
                if all(self.marking[p] >= w for p, w in ins.items())]

    def fire(self, t):
        for p, w in self.pre[t].items():
            self.marking[p] -= w
        for p, w in self.post[t].items():
            self.marking[p] += w


class EngineMatchesReference(RuleBasedStateMachine):
    @initialize(net=plain_nets())
    def setup(self, net):
        self.net = net
        self.marking = net.initial_marking
        self.reference = ReferenceEngine(net)

    @rule(choice=st.integers(0, 1000))
    def fire_one(self, choice):
        names = self.reference.enabled()
        if not names:
            return
        t = names[choice % len(names)]
        before = self.marking
        self.marking = fire(self.net, self.marking, t)
        self.reference.fire(t)
        assert before is not self.marking

    @invariant()
    def same_marking_and_enabled_set(self):
        if not hasattr(self, "net"):
            return
        assert self.marking.to_dict() == self.reference.marking
        mine = [self.net.transition_names[i] for i, e in enumerate(enabled(self.net, self.marking))
                if e]
        assert mine == self.reference.enabled()


EngineMatchesReference.TestCase.settings = settings(max_examples=60, stateful_step_count=25,
                                                    deadline=None)
test_engine_matches_reference = EngineMatchesReference.TestCase
