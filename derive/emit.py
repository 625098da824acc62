"""Turn kernels (derive.kernels) into formatted, deterministic numba source.

Each kernel becomes straight-line scalar code: its inputs are read into locals, the
expressions go through sympy's common-subexpression elimination with fixed temporary
names, and the results are stored into (or added to) the arrays the caller passes.
Every generated file starts with the same header (``module_header``) and every compiled
function with the same decorator (``EmitConfig``).
"""

import textwrap
from dataclasses import dataclass
from functools import cache

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from .fingerprint import SYMPY_VERSION, derivation_hash


@dataclass(frozen=True)
class EmitConfig:
    """How generated code is written: numba.njit's options and the line width."""

    jit_options: tuple = (("cache", True), ("error_model", "numpy"))
    line_width: int = 99

    @property
    def decorator(self):
        options = ", ".join(
            f'{k}="{v}"' if isinstance(v, str) else f"{k}={v}" for k, v in self.jit_options
        )
        return f"@numba.njit({options})"


CONFIG = EmitConfig()


class KernelPrinter(PythonCodePrinter):
    """Python printer that writes small powers as products and half powers with sqrt.

    The root is numpy's, which numba compiles for complex arguments too: the kernels then
    take complex inputs, as the runtime's complex-step derivatives need (derivation §13)."""

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        b = self.parenthesize(base, sp.printing.precedence.PRECEDENCE["Pow"])
        if exp.is_Integer:
            n = abs(int(exp))
            body = "*".join([b] * n) if n <= 4 else f"{b}**{n}"
            return f"({body})" if exp > 0 and n > 1 else (body if exp > 0 else f"(1.0/({body}))")
        if exp.is_Rational and exp.q == 2:
            root = f"np.sqrt({self._print(base)})"
            n = abs(int(exp.p))
            body = root if n == 1 else f"({root}**{n})"
            return body if exp > 0 else f"(1.0/{body})"
        return super()._print_Pow(expr, rational)

    def _print_Rational(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return f"{int(expr)}.0"


def wrap(line, indent, width=CONFIG.line_width):
    """Break a long assignment at spaces, continuing inside the parentheses it opens."""
    if len(indent) + len(line) <= width:
        return [indent + line]
    op = " = " if " = " in line else " += "
    target, expr = line.split(op, 1)
    lines = textwrap.wrap(
        expr,
        width - 1,
        initial_indent=f"{indent}{target}{op}(",
        subsequent_indent=indent + "    ",
        break_long_words=False,
        break_on_hyphens=False,
    )
    lines[-1] += ")"
    return lines


def docstring(kernel, indent="    ", width=CONFIG.line_width):
    """The kernel's doc, then one line per argument: name, shape, in or out, layout."""
    written = kernel.written
    lines = [kernel.doc, ""]
    for a in kernel.args:
        role = {"=": "written", "+=": "added to"}.get(written.get(a), "in")
        lines += textwrap.wrap(
            f"{a.name}: {a.shape}, {role}; {a.layout}",
            width,
            initial_indent=indent,
            subsequent_indent=indent + "    ",
        )
    return '"""' + "\n".join(lines) + f"\n{indent}" + '"""'


@cache
def render_kernel(kernel, config=CONFIG):
    """Source of one kernel and its operation count after CSE."""
    sources, substitutions = {}, {}
    for arg in kernel.inputs:
        sources.update(arg.sources())
        substitutions.update(dict(arg.substitutions))
    exprs = [sp.sympify(out.expr).xreplace(substitutions) for out in kernel.outputs]
    unknown = set().union(*(e.free_symbols for e in exprs)) - set(sources)
    if unknown:
        raise ValueError(f"{kernel.name}: no argument provides {sorted(map(str, unknown))}")
    temps = sp.numbered_symbols("t")
    replacements, reduced = sp.cse(exprs, symbols=temps, order="canonical")
    printer = KernelPrinter({"fully_qualified_modules": True})
    ops = sum(sp.count_ops(e) for _, e in replacements) + sum(sp.count_ops(e) for e in reduced)

    used = set().union(
        *(e.free_symbols for _, e in replacements), *(e.free_symbols for e in reduced)
    )
    body = [f"{s} = {src}" for s, src in sources.items() if s in used]
    body += [f"{s} = {printer.doprint(e)}" for s, e in replacements]
    for out, e in zip(kernel.outputs, reduced, strict=True):
        value = printer.doprint(e)
        if len(out.targets) > 1 and not (e.is_Symbol or e.is_Number):
            tmp = next(temps)
            body.append(f"{tmp} = {value}")
            value = str(tmp)
        body += [f"{t} {out.op} {value}" for t in out.targets]
    lines = [
        config.decorator,
        f"def {kernel.name}({', '.join(a.name for a in kernel.args)}):",
        "    " + docstring(kernel),
    ]
    for line in body:
        lines += wrap(line, "    ", config.line_width)
    return "\n".join(lines) + "\n", ops


def constant(name, value, width=CONFIG.line_width):
    """``name = value``; a dict that does not fit on one line has one item per line (nested
    dicts likewise)."""
    return f"{name} = " + _literal(value, "", width - len(name) - 3)


def _literal(value, indent, width):
    text = repr(value)
    if len(indent) + len(text) <= width or not isinstance(value, dict):
        return text
    inner = indent + "    "
    items = [
        f"{inner}{k!r}: {_literal(v, inner, width - len(repr(k)) - 2)}," for k, v in value.items()
    ]
    return "\n".join(["{", *items, indent + "}"])


def module_header(title, imports=("import numba",)):
    """The first lines of every generated file: its docstring, where it comes from, how to
    regenerate it, its imports and the derivation hash."""
    return [
        f'"""{title}"""',
        "# GENERATED by derive/ (python -m stewart_sim.derive) -- DO NOT EDIT.",
        "# Regenerate with `make derive`; `make check-generated` compares with a fresh derivation.",
        f"# sympy {SYMPY_VERSION}; derivation hash {derivation_hash()}.",
        *imports,
        "",
        f'DERIVATION_HASH = "{derivation_hash()}"',
    ]


def render_module(title, kernels, constants, config=CONFIG):
    """A whole generated module of kernels: header, constants, kernels; and the operation counts."""
    rendered = [render_kernel(k, config) for k in kernels]
    ops = {k.name: n for k, (_, n) in zip(kernels, rendered, strict=True)}
    body = "\n".join(src for src, _ in rendered)
    header = module_header(title, imports_of(body))
    constants = {**constants, "OPERATION_COUNTS": ops}
    header += [constant(name, value, config.line_width) for name, value in constants.items()]
    return "\n".join(header) + "\n\n\n" + "\n\n".join(src for src, _ in rendered), ops


def imports_of(source):
    """The import lines a module's source needs: math and numpy only if it calls them."""
    return (
        *(("import math", "") if "math." in source else ()),
        "import numba",
        *(("import numpy as np",) if "np." in source else ()),
    )


def render_dispatch(title, kernels_by_form, imports, constants, forms, config=CONFIG):
    """A module of kernels that take a form first and call that form's kernel.

    ``kernels_by_form``: {kernel name: [(module, kernel) for each form index]}; the kernels of
    one name have the same arguments in every form; ``forms``: the forms, in index order.

    Each form has its own class (``Form<k>``, an empty NamedTuple) whose instance is its token
    (``FORM_TOKENS[k]``); compiled code receives the token, so the form is part of a compiled
    function's type: numba compiles, and caches, one specialization per form, each with that
    form's kernels only (the dispatch is an ``overload`` resolved while typing).  An empty
    NamedTuple keeps numba's fast typing of the arguments (an IntEnum member would not).  From
    Python the dispatch takes the token or the index.
    """
    lines = module_header(
        title,
        (
            "from typing import NamedTuple",
            "",
            "from numba.core import types",
            "from numba.core.errors import TypingError",
            "from numba.extending import overload",
            "",
            imports,
        ),
    )
    lines += [constant(name, value, config.line_width) for name, value in constants.items()]
    for k, form in enumerate(forms):
        lines += [
            "",
            "",
            f"class Form{k}(NamedTuple):",
            f'    """The token of form {k}, {form}: its class is the form."""',
        ]
    classes = ", ".join(f"Form{k}" for k in range(len(forms)))
    lines += [
        "",
        "",
        f"FORM_CLASSES = ({classes})",
        "FORM_TOKENS = tuple(form() for form in FORM_CLASSES)",
        '"""The token of each form, in the order of FORMS: the value of CompiledModel.form.',
        'Tokens are empty tuples: tell them apart by their class (``index_of``), never by ==."""',
        "",
        "",
        "def index_of(form):",
        '    """The index of a form given by its index or its token (from Python)."""',
        "    return form if isinstance(form, int) else FORM_CLASSES.index(type(form))",
        "",
        "",
        "def form_index_of(form):",
        '    """The index of a form from its numba type (while compiling the dispatch\'s '
        'overloads)."""',
        "    if isinstance(form, types.BaseNamedTuple) and form.instance_class in FORM_CLASSES:",
        "        return FORM_CLASSES.index(form.instance_class)",
        '    raise TypingError(f"a model form must be one of FORM_TOKENS, got {form}")',
    ]
    for name, per_form in kernels_by_form.items():
        first = per_form[0][1]
        args = ", ".join(a.name for a in first.args)
        lines += [
            "",
            "",
            f"def {name}(form, {args}):",
            "    " + docstring(first),
            "    index = index_of(form)",
        ]
        for k, (module, _) in enumerate(per_form):
            keyword = "if" if k == 0 else "elif"
            lines += [f"    {keyword} index == {k}:", f"        {module}.{name}({args})"]
        lines += [
            "",
            "",
            f"@overload({name})",
            f"def _{name}(form, {args}):",
            "    index = form_index_of(form)",
        ]
        for k, (module, _) in enumerate(per_form):
            keyword = "if" if k == 0 else "elif"
            lines += [
                f"    {keyword} index == {k}:",
                "",
                f"        def impl(form, {args}):",
                f"            {module}.{name}({args})",
                "",
            ]
        lines += ["    return impl"]
    return "\n".join(lines) + "\n"
