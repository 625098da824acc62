"""The printer and emitter on toy kernels: a change there is caught here in seconds, not by the
one-minute re-derivation of test_generated."""

import math
import types

import numba
import numpy as np
import pytest
import sympy as sp

from stewart_sim.derive import emit
from stewart_sim.derive.kernels import Argument, Kernel, Target

a, b, c = sp.symbols("a b c", real=True)
ROW = Argument("i", "int", "the row")
INPUT = Argument("v", "(2,)", "toy input [a, b]", (a, b))
PER_ROW = Argument("w", "(3, 1)", "toy per-row input [c]", (c,), row=ROW)
ANGLE = Argument(
    "s",
    "(2,)",
    "[sin a, cos a]",
    (sp.Symbol("sa"), sp.Symbol("ca")),
    substitutions=((sp.sin(a), sp.Symbol("sa")), (sp.cos(a), sp.Symbol("ca"))),
)
OUT = Argument("out", "(3,)", "toy output")
SYM = Argument("S", "(2, 2)", "toy symmetric output")


def printed(expr):
    return emit.KernelPrinter({"fully_qualified_modules": True}).doprint(expr)


@pytest.mark.parametrize(
    "expr, text",
    [
        (a**2, "(a*a)"),
        (a**4, "(a*a*a*a)"),
        (a**7, "(a**7)"),
        (1 / a, "(1.0/(a))"),
        (a**-2, "(1.0/(a*a))"),
        (sp.sqrt(a), "np.sqrt(a)"),
        (a ** sp.Rational(-1, 2), "(1.0/np.sqrt(a))"),
        (a ** sp.Rational(3, 2), "(np.sqrt(a)**3)"),
        (sp.Rational(1, 4) * a, "(0.25)*a"),
        (sp.Integer(3) + a, "a + 3.0"),
    ],
)
def test_printer(expr, text):
    assert printed(expr) == text


def test_wrap_keeps_width_and_parentheses():
    line = "t1 = " + " + ".join(f"a{k}*b{k}" for k in range(60))
    lines = emit.wrap(line, "    ", width=60)
    assert len(lines) > 1 and all(len(x) <= 60 for x in lines)
    assert lines[0].startswith("    t1 = (") and lines[-1].endswith(")")
    assert (
        "".join(x.strip() for x in lines).replace(" ", "")
        == line.replace("t1 = ", "t1=(").replace(" ", "") + ")"
    )
    assert emit.wrap("x = 1", "    ") == ["    x = 1"]


def test_constant_one_item_per_line_when_long():
    assert emit.constant("A", {"x": 1}) == "A = {'x': 1}"
    long = emit.constant("A", {f"key{k}": {"doc": "d" * 30} for k in range(4)}, width=40)
    assert long.splitlines()[0] == "A = {" and long.splitlines()[-1] == "}"
    assert eval(long.removeprefix("A = ")) == {f"key{k}": {"doc": "d" * 30} for k in range(4)}


def test_decorator_from_one_config():
    assert emit.CONFIG.decorator == '@numba.njit(cache=True, error_model="numpy")'
    assert emit.EmitConfig(jit_options=(("cache", False),)).decorator == "@numba.njit(cache=False)"


def toy_kernel():
    k = Kernel("toy", "A toy kernel.", (INPUT, PER_ROW, ANGLE, ROW, OUT, SYM))
    k.set(OUT[0], a * b + sp.sin(a) ** 2)
    k.set(OUT[ROW], c * sp.cos(a), "+=")
    k.set_symmetric(SYM, sp.Matrix([[a, b * c], [b * c, a + c]]))
    return k


def compile_source(source):
    namespace = {"math": math, "numba": numba}
    exec(compile(source, "<toy>", "exec"), namespace)
    return namespace


def test_toy_kernel_compiles_and_computes():
    """The emitted kernel reads each input from its place (rows by the index argument, sin/cos
    from their substitutions), stores and adds where told, and fills both halves of a symmetric
    pair: the values of the expressions to 1e-15."""
    source, ops = emit.render_kernel(toy_kernel(), emit.EmitConfig(jit_options=(("cache", False),)))
    assert "w[i, 0]" in source and "s[0]" in source and "math.sin" not in source and ops > 0
    toy = compile_source(source)["toy"]
    va, vb = 0.3, -1.7
    w = np.array([[0.5], [2.0], [-1.0]])
    out, S = np.array([10.0, 20.0, 30.0]), np.zeros((2, 2))
    toy(np.array([va, vb]), w, np.array([math.sin(va), math.cos(va)]), 1, out, S)
    np.testing.assert_allclose(
        out, [va * vb + math.sin(va) ** 2, 20.0 + 2.0 * math.cos(va), 30.0], rtol=1e-15
    )
    np.testing.assert_allclose(S, [[va, vb * 2.0], [vb * 2.0, va + 2.0]], rtol=1e-15)


def test_docstring_lists_every_argument():
    source, _ = emit.render_kernel(toy_kernel())
    for line in (
        "v: (2,), in; toy input [a, b]",
        "w: (3, 1), in; toy per-row input [c]",
        "i: int, in; the row",
        "out: (3,), written; toy output",
        "S: (2, 2), written; toy symmetric output",
    ):
        assert line in source, line


def test_rendering_is_deterministic():
    assert emit.render_kernel(toy_kernel())[0] == emit.render_kernel(toy_kernel())[0]


def test_unknown_symbol_names_the_kernel():
    k = Kernel("broken", "Uses a symbol no argument gives.", (INPUT, OUT))
    k.set(OUT[0], a + sp.Symbol("nowhere"))
    with pytest.raises(ValueError, match="broken.*nowhere"):
        emit.render_kernel(k)


def test_targets_and_written_arguments_are_typed():
    k = toy_kernel()
    assert (
        str(OUT[ROW]) == "out[i]" and str(SYM[0, 1]) == "S[0, 1]" and isinstance(SYM[1, 0], Target)
    )
    assert k.written == {OUT: "=", SYM: "="} and k.inputs == (INPUT, PER_ROW, ANGLE, ROW)
    assert PER_ROW.element(0) == "w[i, 0]" and INPUT.sources() == {a: "v[0]", b: "v[1]"}


def test_dispatch_calls_each_forms_module():
    """The dispatch kernel calls, for form k, the k-th module's kernel with the same arguments:
    from Python with the index or the token, and from compiled code with the token, each form
    compiled apart (its own specialization, containing that form's kernel only)."""
    kernel = Kernel("f", "Doc.", (INPUT, OUT))
    source = emit.render_dispatch(
        "Toy dispatch.",
        {"f": [("m0", kernel), ("m1", kernel)]},
        "from toy import m0, m1",
        {"FORMS": ("x", "y")},
        ("x", "y"),
    )
    assert "DERIVATION_HASH" in source and "FORMS = ('x', 'y')" in source
    body = source.split("from toy import m0, m1", 1)[1]

    @numba.njit
    def first(v, out):
        out[0] = 1.0

    @numba.njit
    def second(v, out):
        out[0] = 2.0

    m0, m1 = types.ModuleType("m0"), types.ModuleType("m1")
    m0.f, m1.f = first, second
    namespace = {"m0": m0, "m1": m1}
    exec(
        "from typing import NamedTuple\nfrom numba.core import types\nfrom numba.core.errors "
        "import TypingError\n"
        "from numba.extending import overload",
        namespace,
    )  # the module's own imports
    assert all(
        line in source
        for line in ("from typing import NamedTuple", "from numba.extending import overload")
    )
    exec(compile(body, "<dispatch>", "exec"), namespace)
    tokens = namespace["FORM_TOKENS"]
    assert [type(t).__name__ for t in tokens] == ["Form0", "Form1"]
    for form, expected in ((0, 1.0), (1, 2.0), (tokens[0], 1.0), (tokens[1], 2.0)):
        out = np.zeros(1)
        namespace["f"](form, np.zeros(2), out)
        assert out[0] == expected
    f = namespace["f"]

    @numba.njit
    def call(form, v, out):
        f(form, v, out)

    for token, expected in zip(tokens, (1.0, 2.0), strict=True):
        out = np.zeros(1)
        call(token, np.zeros(2), out)
        assert out[0] == expected
    assert len(call.signatures) == 2  # one specialization per form
