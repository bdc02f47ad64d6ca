"""Hypothesis strategies for random plain nets and markings."""

from __future__ import annotations

from hypothesis import strategies as st

from petrikit import Net, NetBuilder


@st.composite
def plain_nets(draw: st.DrawFn, max_places: int = 6, max_transitions: int = 6,
               inhibitors: bool = False) -> Net:
    n_p = draw(st.integers(1, max_places))
    n_t = draw(st.integers(1, max_transitions))
    b = NetBuilder("random")
    for i in range(n_p):
        b.place(f"p{i}", tokens=draw(st.integers(0, 3)))
    for j in range(n_t):
        b.transition(f"t{j}", priority=draw(st.integers(0, 1)))
        ins = draw(st.sets(st.integers(0, n_p - 1), max_size=3))
        outs = draw(st.sets(st.integers(0, n_p - 1), max_size=3))
        for i in sorted(ins):
            b.arc(f"p{i}", f"t{j}", weight=draw(st.integers(1, 2)))
        for i in sorted(outs):
            b.arc(f"t{j}", f"p{i}", weight=draw(st.integers(1, 2)))
        if inhibitors:
            for i in sorted(draw(st.sets(st.integers(0, n_p - 1), max_size=2))):
                b.inhibitor(f"p{i}", f"t{j}", weight=draw(st.integers(1, 3)))
    return b.build()


_NAMES = st.one_of(
    st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True),
    st.builds(lambda b, i: f"{b}[{i}]", st.sampled_from(["fork", "p", "cell"]),
              st.integers(-3, 30)),
    st.sampled_from(["place", "on", "two words", "x-y", "é", 'quote"d', "with\\slash"]),
)

_COLORS = {
    "C": ("enum", ["a", "b", "c"]),
    "Level": ("int", list(range(6))),
    "R": ("real", [0.5, -1.25, 3.0, 1e-3]),
    "P": ("product", [("a", 1), ("c", -2)]),
    "S": ("string", ["x", "hello world", ""]),
    "B": ("bool", [True, False]),
}


def _literal(color: str, value) -> str:
    kind = _COLORS[color][0]
    if kind == "enum":
        return value
    if kind == "product":
        return f"({value[0]}, {value[1]})"
    if kind == "string":
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if kind == "bool":
        return "true" if value else "false"
    return f"({value!r})" if value < 0 else repr(value)


@st.composite
def any_nets(draw: st.DrawFn) -> Net:
    """Random nets, plain and colored, timed and synchronized, for round trips."""
    from petrikit import BOOL, EnumColors, IntColors, ProductColors, RealColors, StringColors

    b = NetBuilder(draw(_NAMES), params={"K": draw(st.integers(0, 9)), "rate": 0.5})
    sets = {"C": EnumColors("C", ("a", "b", "c")), "Level": IntColors("Level", 0, 5),
            "R": RealColors("R"), "S": StringColors("S"), "B": BOOL}
    sets["P"] = ProductColors("P", (sets["C"], IntColors("int")))
    for name in ("C", "Level", "R", "P", "S"):
        b.colorset(name, sets[name])
    names = draw(st.lists(_NAMES, min_size=2, max_size=12, unique=True))
    n_places = draw(st.integers(1, len(names) - 1))
    places: list[tuple[str, str | None]] = []
    for name in names[:n_places]:
        color = draw(st.sampled_from([None, None, "C", "Level", "R", "P", "S", "B"]))
        if color is None:
            b.place(name, tokens=draw(st.integers(0, 5)),
                    annotations=draw(st.sampled_from([{}, {"kind": "count"}, {"n": 2.5}])))
        else:
            values = draw(st.lists(st.sampled_from(_COLORS[color][1]), max_size=4))
            b.place(name, color="bool" if color == "B" else color, tokens=values)
        places.append((name, color))
    for k, name in enumerate(names[n_places:]):
        ins = draw(st.lists(st.sampled_from(places), max_size=3, unique_by=lambda p: p[0]))
        outs = draw(st.lists(st.sampled_from(places), max_size=3, unique_by=lambda p: p[0]))
        bound: dict[str, str] = {}
        arcs = []
        for j, (place, color) in enumerate(ins):
            weight = draw(st.integers(1, 3))
            if color is None:
                arcs.append((place, name, weight, None))
            elif draw(st.booleans()):
                var = f"v{k}_{j}"
                bound[var] = color
                arcs.append((place, name, weight, var))
            else:
                value = draw(st.sampled_from(_COLORS[color][1]))
                arcs.append((place, name, weight, _literal(color, value)))
        for place, color in outs:
            weight = draw(st.integers(1, 2))
            if color is None:
                arcs.append((name, place, weight, None))
                continue
            same = [v for v, c in bound.items() if c == color]
            if same and draw(st.booleans()):
                inscription = draw(st.sampled_from(same))
                if color == "Level" and draw(st.booleans()):
                    inscription = f"if {inscription} > 2 then 2'{inscription} else 1'K"
            else:
                value = draw(st.sampled_from(_COLORS[color][1]))
                inscription = _literal(color, value)
                if draw(st.booleans()):
                    inscription = f"{draw(st.integers(0, 3))}'{inscription}"
            arcs.append((name, place, weight, inscription))
        numeric = [v for v, c in bound.items() if c in ("Level", "R")]
        guard = None
        if numeric and draw(st.booleans()):
            guard = f"{numeric[0]} >= K - 3 or not ({numeric[0]} != 1)"
        trigger = draw(st.sampled_from(["immediate", "after", "on"]))
        kwargs: dict = {}
        if trigger == "after":
            kwargs["after"] = f"abs({numeric[0]}) * rate" if numeric else \
                draw(st.sampled_from(["2.5", "K", "rate * 2 + 1"]))
        elif trigger == "on":
            kwargs["on"] = draw(st.sampled_from(["go", "stop", "tick"]))
            kwargs["fields"] = draw(st.sampled_from([(), ("speed",), ("a", "b")]))
        b.transition(name, guard=guard, priority=draw(st.integers(-2, 2)),
                     annotations=draw(st.sampled_from([{}, {"doc": "a \"quoted\" note"},
                                                       {"level": 3, "ok": True}])), **kwargs)
        for src, dst, weight, inscription in arcs:
            b.arc(src, dst, weight=weight, inscription=inscription)
    return b.build()
