from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from petrikit import (
    EnumColors,
    EvaluationError,
    ExpressionError,
    ExpressionSyntaxError,
    IntColors,
    Multiset,
    RealColors,
    compile_expression,
    parse_expression,
)
from petrikit.core.petri.colors import BOOL, INT, REAL, STRING, UNIT, ColorError, ProductColors
from petrikit.core.petri.expr import (
    BinOp,
    Call,
    Compare,
    Cond,
    Const,
    Copies,
    MSum,
    Name,
    TupleExpr,
    UnaryOp,
)


def test_color_membership():
    assert UNIT.contains(())
    assert BOOL.contains(True)
    assert not BOOL.contains(1)
    assert INT.contains(3)
    assert not INT.contains(True)
    assert not INT.contains(3.0)
    assert REAL.contains(3)
    assert REAL.contains(2.5)
    assert not REAL.contains(float("nan"))
    assert STRING.contains("x")
    assert not STRING.contains(1)
    assert IntColors("d", 1, 6).values() == (1, 2, 3, 4, 5, 6)
    assert not IntColors("d", 1, 6).contains(7)
    assert not RealColors("r", 0.0, 1.0).contains(1.5)
    assert ProductColors("P", (INT, BOOL)).contains((1, False))
    assert not ProductColors("P", (INT, BOOL)).contains((1, 2))
    with pytest.raises(ColorError, match="not in color set"):
        EnumColors("C", ("a",)).check("b", "place 'p'")
    with pytest.raises(ColorError, match="no members"):
        EnumColors("C", ())


@given(st.lists(st.sampled_from(["a", "b", "c"]), max_size=12))
def test_multisets_are_canonical_whatever_the_order(values):
    forward = Multiset.of(*values)
    backward = Multiset.of(*reversed(values))
    assert forward == backward
    assert hash(forward) == hash(backward)
    assert forward.size == len(values)
    assert (forward + backward) - backward == forward


def test_multiset_operations():
    a = Multiset({"r": 2, "g": 1})
    assert a.count("r") == 2
    assert a.count("x") == 0
    assert Multiset({"r": 1}) <= a
    assert not Multiset({"r": 3}) <= a
    with pytest.raises(ColorError, match="only 2 present"):
        a - Multiset({"r": 3})
    assert str(a) == "1'g ++ 2'r"


@pytest.mark.parametrize(
    ("text", "env", "expected"),
    [
        ("1 + 2 * 3", {}, 7),
        ("(1 + 2) * 3", {}, 9),
        ("7 // 2", {}, 3),
        ("7 % 4", {}, 3),
        ("7 / 2", {}, 3.5),
        ("-x + 1", {"x": 4}, -3),
        ("x > 1 and not y", {"x": 2, "y": False}, True),
        ("x < 1 or y", {"x": 2, "y": True}, True),
        ("if x == 1 then 10 else 20", {"x": 1}, 10),
        ("min(3, x, 5)", {"x": 1}, 1),
        ("max(3, x)", {"x": 9}, 9),
        ("abs(-2.5)", {}, 2.5),
        ("round(2.567, 2)", {}, 2.57),
        ("floor(2.5) + ceil(2.1)", {}, 5),
        ("(x, x + 1)", {"x": 1}, (1, 2)),
        ('"ab" + "c"', {}, "abc"),
        ("2'x", {"x": "r"}, Multiset({"r": 2})),
        ("x ++ 2'y", {"x": 1, "y": 2}, Multiset({1: 1, 2: 2})),
        ("1e3", {}, 1000.0),
        ("true == false", {}, False),
    ],
)
def test_evaluation(text, env, expected):
    assert compile_expression(parse_expression(text))(env) == expected


@pytest.mark.parametrize(
    ("text", "env", "message"),
    [
        ("x / y", {"x": 1, "y": 0}, "division by zero"),
        ("x + 1", {}, "variable 'x' has no value"),
        ("x and true", {"x": 1}, "must be true or false"),
        ('x + 1', {"x": "a"}, "needs numbers"),
        ("if x then 1 else 2", {"x": 3}, "the if condition must be true or false"),
        ("n'1", {"n": -1}, "whole number >= 0"),
    ],
)
def test_evaluation_errors_are_petrikit_errors(text, env, message):
    with pytest.raises(EvaluationError, match=message):
        compile_expression(parse_expression(text))(env)


@pytest.mark.parametrize(
    "text",
    ["1 +", "x = 1", "(1, 2", "__import__('os')", "x.real", "f(", "lambda: 1", "x[0]", ""],
)
def test_syntax_errors_carry_a_position(text):
    with pytest.raises(ExpressionSyntaxError) as info:
        parse_expression(text)
    assert info.value.line >= 0


def test_only_the_fixed_functions_exist():
    with pytest.raises(ExpressionError, match="unknown function 'open'"):
        compile_expression(parse_expression('open("/etc/passwd")'))
    with pytest.raises(ExpressionError, match="unknown function 'eval'"):
        compile_expression(parse_expression('eval("1")'))


def test_constants_are_folded_and_bad_constants_fail_at_compile_time():
    with pytest.raises(ExpressionError, match="division by zero"):
        compile_expression(parse_expression("N / 0"), {"N": 1})
    assert compile_expression(parse_expression("N * 2"), {"N": 4})({}) == 8


names = st.sampled_from(["x", "y", "z"])
leaves = st.one_of(
    st.integers(0, 50).map(Const),
    st.floats(0, 100, allow_nan=False, allow_infinity=False).map(Const),
    st.booleans().map(Const),
    st.text("ab", max_size=3).map(Const),
    names.map(Name),
)


def _trees(children):
    return st.one_of(
        st.tuples(st.sampled_from(["+", "-", "*", "/", "//", "%", "and", "or"]), children,
                  children).map(lambda a: BinOp(*a)),
        st.tuples(st.sampled_from(["==", "!=", "<", "<=", ">", ">="]), children,
                  children).map(lambda a: Compare(*a)),
        st.tuples(st.sampled_from(["-", "not"]), children).map(lambda a: UnaryOp(*a)),
        st.tuples(children, children, children).map(lambda a: Cond(*a)),
        st.tuples(st.sampled_from(["min", "max"]), st.lists(children, min_size=1, max_size=3)
                  ).map(lambda a: Call(a[0], tuple(a[1]))),
        st.lists(children, min_size=0, max_size=3).map(lambda xs: TupleExpr(tuple(xs))),
        st.tuples(st.integers(0, 4).map(Const), children).map(lambda a: Copies(*a)),
        st.lists(children, min_size=2, max_size=3).map(lambda xs: MSum(tuple(xs))),
    )


expressions = st.recursive(leaves, _trees, max_leaves=12)


def _normal(node):
    """The AST the parser gives for a printed tree: -<positive literal> is a literal,
    and a sum nested as the first term of a sum is flattened."""
    if isinstance(node, UnaryOp) and node.op == "-":
        inner = _normal(node.operand)
        if isinstance(inner, Const) and isinstance(inner.value, int | float) \
                and not isinstance(inner.value, bool) and inner.value > 0:
            return Const(-inner.value)
        return UnaryOp("-", inner)
    if isinstance(node, MSum):
        terms = [_normal(t) for t in node.terms]
        if isinstance(terms[0], MSum):
            terms = [*terms[0].terms, *terms[1:]]
        return MSum(tuple(terms))
    if isinstance(node, Const):
        return node
    if isinstance(node, Name):
        return node
    fields = {k: getattr(node, k) for k in node.__dataclass_fields__}
    for k, v in fields.items():
        if isinstance(v, tuple):
            fields[k] = tuple(_normal(x) for x in v)
        elif hasattr(v, "__dataclass_fields__"):
            fields[k] = _normal(v)
    return type(node)(**fields)


@given(expressions)
def test_printing_then_parsing_gives_the_same_tree(tree):
    assert parse_expression(str(tree)) == _normal(tree)


def test_a_constant_if_condition_that_is_not_a_truth_value_is_an_expression_error():
    from petrikit.core.petri.expr import compile_expression, parse_expression
    from petrikit.errors import ExpressionError

    with pytest.raises(ExpressionError, match="the if condition must be true or false"):
        compile_expression(parse_expression("if g then 1 else 2"), {"g": "g"})


_VALUES = [st.integers(-5, 40), st.text(max_size=2), st.one_of(st.integers(0, 3), st.booleans()),
           st.one_of(st.integers(0, 9), st.text(max_size=1))]


@pytest.mark.parametrize("values", _VALUES, ids=["int", "str", "int-bool", "int-str"])
def test_adding_and_removing_a_few_values_is_the_canonical_multiset(values):
    # a few values into or out of a large multiset of one type go by bisection: the
    # result must be the multiset built from scratch, to the order of its items
    from petrikit.core.petri.colors import Multiset

    pairs = st.lists(st.tuples(values, st.integers(1, 3)), max_size=40)

    @settings(max_examples=100, deadline=None)
    @given(pairs, st.lists(st.tuples(values, st.integers(1, 3)), max_size=4))
    def check(big, small):
        a, b = Multiset(big), Multiset(small)
        summed = a + b
        assert summed.items() == Multiset(list(a.items()) + list(b.items())).items()
        assert summed.size == a.size + b.size
        assert hash(summed) == hash(Multiset(summed.as_dict()))
        if b <= a:
            left = a - b
            theirs = b.as_dict()
            expected = {v: n - theirs.get(v, 0) for v, n in a.items()}
            assert left.items() == Multiset(expected).items()
            assert left.size == a.size - b.size
        else:
            with pytest.raises(ColorError, match="cannot remove"):
                a - b

    check()
