"""The printer and emitter on toy kernels: a change there is caught here in seconds, not by the
one-minute re-derivation of test_generated."""

import math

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


def test_dispatch_names_each_forms_kernels_and_one_type_calls_them_all():
    """The dispatch module names, for each form, the module of each kernel, and each kernel's
    signature (a parameter is float64 whatever the values; complex variants for the complex
    step); C callbacks compiled from two forms' modules fill a ``Kernels`` each, and one
    compiled caller, compiled once, calls each form's kernel; the not-compiled stand-in writes
    NaN into the first element of each output."""
    param = Argument("p", "(1,)", "toy parameter", (c,), parameter=True)
    kernel = Kernel("f", "Doc.", (INPUT, param, ROW, OUT), complex_step=True)
    kernel.set(OUT[ROW], a + c)
    source = emit.render_dispatch(
        "Toy dispatch.",
        {"f": [("m0", kernel), ("m1", kernel)]},
        "from toy import m0, m1",
        {"FORMS": ("x", "y")},
        ("x", "y"),
    )
    assert "DERIVATION_HASH" in source and "FORMS = ('x', 'y')" in source
    body = source.split("from toy import m0, m1", 1)[1]
    namespace: dict = {}
    exec("from typing import Any, NamedTuple\nimport numpy as np", namespace)
    exec(compile(body, "<dispatch>", "exec"), namespace)
    assert namespace["SOURCES"] == {"x": {"f": "m0"}, "y": {"f": "m1"}}
    assert namespace["KERNELS"] == {"f": ("f", "float64"), "f_complex": ("f", "complex128")}
    assert namespace["SIGNATURES"] == {
        "f": ("float64[::1]", "float64[::1]", "int64", "float64[::1]"),
        "f_complex": ("complex128[::1]", "float64[::1]", "int64", "complex128[::1]"),
    }
    Kernels = namespace["Kernels"]
    assert Kernels._fields == ("f", "f_complex")

    def first(v, p, i, out):
        out[i] = v[0] + p[0]

    def second(v, p, i, out):
        out[i] = 2.0 * v[0]

    def callback(function, field):
        return numba.cfunc(f"void({', '.join(namespace['SIGNATURES'][field])})")(function)

    forms = [Kernels(callback(f, "f"), callback(f, "f_complex")) for f in (first, second)]
    stand_in = Kernels(
        callback(namespace["not_compiled_f"], "f"),
        callback(namespace["not_compiled_f"], "f_complex"),
    )

    @numba.njit
    def call(form, v, p, out):
        form.f(v, p, 1, out)

    for form, expected in zip(forms, (3.5, 6.0), strict=True):
        out = np.zeros(3)
        call(form, np.array([3.0, 0.0]), np.array([0.5]), out)
        assert out.tolist() == [0.0, expected, 0.0]
    assert len(call.signatures) == 1  # one compiled caller for every form
    out = np.zeros(3)
    call(stand_in, np.array([3.0, 0.0]), np.array([0.5]), out)
    assert np.isnan(out[0]) and out[1:].tolist() == [0.0, 0.0]
