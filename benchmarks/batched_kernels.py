"""Batched leg kernels (the batch index innermost) against the scalar kernel: a measurement.

Question (the issue): does a ``leg_terms`` that evaluates B simulations at once, with the batch
as the innermost loop so that LLVM can vectorize across simulations, cost less per simulation
than the scalar generated kernel called B times?

The prototype below emits the batched kernel from the same derivation and the same CSE as
``derive.emit.render_kernel`` (same sympy.cse call, same temporaries, same printer), but
writes every per-simulation array with one more index, the simulation k:

* ``inner`` layout, shape (..., B): q (9, B), xd (6, B), l (6, B), J (6, 6, B), M (6, 6, B),
  c (6, B), G (6, B); the body is wrapped in ``for k in range(B):`` and reads ``q[3, k]``, so
  consecutive k are consecutive in memory (what the loop vectorizer needs);
* ``lanes`` layout W (W = 8, 16): B / W chunks of W simulations, each argument one packed,
  flat block per chunk with every row at a literal offset (state s = [q, xd] (B / W, 15 W),
  terms t = [M, c, G] (B / W, 48 W), l (6, B / W, W), J (6, B / W, 6 W)); the body inside
  ``for ch in range(B / W): for k in range(W):``.

The model (joints, platform, leg moments) is shared by the batch and read once, before the
loop.  Nothing here is generated into generated/; ``run()`` prints the table: per simulation
and per leg, the scalar kernel (its C callback ``form.leg_terms`` in a compiled loop over the B
states) against the batched kernels with fastmath off (as the product compiles) and on, for
B = 1, 4, 8, 16, 64, on one core, and how much of the batched kernels' arithmetic LLVM put in
vector registers.  Run with ``python -m benchmarks.batched_kernels``.
"""

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # one core; the kernels are serial anyway

import re  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from functools import cache  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks.timing import best  # noqa: E402
from stewart_sim.model.kernels import KERNEL_FIELDS  # noqa: E402

FORM = ("A", "exact")
BATCHES = (1, 4, 8, 16, 64)
PER_SIMULATION = ("q", "xd", "l", "J", "M", "c", "G")  # arrays that get the batch index


# -- the prototype emitter ----------------------------------------------------------------
@cache
def leg_terms_kernel(jacobian=FORM[0], angular_velocity=FORM[1]):
    """derive.kernels' leg_terms of one form (the sympy derivation, cached in this process)."""
    from stewart_sim.derive import kernels

    return kernels.leg_kernels(jacobian, angular_velocity)[0]


@cache
def _cse(kernel):
    """The CSE of derive.emit.render_kernel, step for step: sources, substitutions, the same
    sympy.cse call with the same temporaries (so the arithmetic is the product's)."""
    import sympy as sp

    sources, substitutions = {}, {}
    for arg in kernel.inputs:
        sources.update({s: (arg, k) for k, s in enumerate(arg.symbols)})
        substitutions.update(dict(arg.substitutions))
    exprs = [sp.sympify(out.expr).xreplace(substitutions) for out in kernel.outputs]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("t"), order="canonical")
    return sources, replacements, reduced


# Rows of the packed arrays of the "lanes" layout: the state s = [q, xd] and the summed terms
# t = [M (row-major), c, G], each row W lanes long.
STATE_ROWS = {"q": 0, "xd": 9}
TERM_ROWS = {"M": 0, "c": 36, "G": 42}


def _element(array, index, layout, lanes=8):
    """Source text of array[index] in a layout, with the simulation k where the array has one.

    inner: ``M[a, b, k]``; lanes: chunk ``ch`` of W simulations, every
    row at a literal offset (so that LLVM sees constant distances between the accesses of one
    array): ``t[ch, (6a + b) W + k]``, ``s[ch, r W + k]``, ``J[i, ch, j W + k]``,
    ``l[i, ch, k]`` (the leg first, so that its offset is the same for the whole loop).
    """
    index = list(index)
    if array not in PER_SIMULATION:
        return f"{array}[{', '.join(index)}]"
    if layout == "inner":
        return f"{array}[{', '.join(index + ['k'])}]"
    W = lanes
    if array in STATE_ROWS:
        return f"s[ch, {(STATE_ROWS[array] + int(index[0])) * W} + k]"
    if array in TERM_ROWS:
        row = TERM_ROWS[array] + (
            6 * int(index[0]) + int(index[1]) if array == "M" else int(index[0])
        )
        return f"t[ch, {row * W} + k]"
    if array == "J":  # J[i, j], i the leg argument
        return f"J[{index[0]}, ch, {int(index[1]) * W} + k]"
    return f"l[{index[0]}, ch, k]"  # l[i]


def arguments(kernel, layout):
    names = [a.name for a in kernel.args]
    if layout != "lanes":
        return names
    names = [n for n in names if n not in ("q", "xd", "M", "c", "G")]
    return ["s"] + names + ["t"]


def batched_source(kernel, name, layout="inner", fastmath=False, lanes=8):
    """Source of a batched leg_terms: the straight-line body of the scalar kernel (same CSE,
    same printer) inside ``for k in range(B)`` (inner: arguments as the scalar kernel's, with
    the batch index last) or ``for ch in range(chunks): for k in range(W)`` (lanes:
    ``name(s, b, gt, platform, leg, i, l, J, t)``, see ``_element``)."""
    import sympy as sp

    from stewart_sim.derive.emit import CONFIG, KernelPrinter, wrap

    sources, replacements, reduced = _cse(kernel)
    temps = sp.numbered_symbols("u")
    printer = KernelPrinter({"fully_qualified_modules": True})
    used = set().union(
        *(e.free_symbols for _, e in replacements), *(e.free_symbols for e in reduced)
    )

    def element(array, index):
        return _element(array, [str(i) for i in index], layout, lanes)

    def read(arg, k):
        return element(arg.name, [k] if arg.row is None else [arg.row.name, k])

    shared = [
        f"{s} = {read(a, k)}"
        for s, (a, k) in sources.items()
        if s in used and a.name not in PER_SIMULATION
    ]
    body = [
        f"{s} = {read(a, k)}"
        for s, (a, k) in sources.items()
        if s in used and a.name in PER_SIMULATION
    ]
    body += [f"{s} = {printer.doprint(e)}" for s, e in replacements]
    for out, e in zip(kernel.outputs, reduced, strict=True):
        value = printer.doprint(e)
        if len(out.targets) > 1 and not (e.is_Symbol or e.is_Number):
            tmp = next(temps)
            body.append(f"{tmp} = {value}")
            value = str(tmp)
        for t in out.targets:
            index = [i.name if hasattr(i, "name") else i for i in t.index]
            body.append(f"{element(t.array.name, index)} {out.op} {value}")
    options = ", ".join(
        f'{k}="{v}"' if isinstance(v, str) else f"{k}={v}"
        for k, v in CONFIG.jit_options
        if k != "cache"
    )
    lines = [
        f"@numba.njit({options}, fastmath={fastmath})",
        f"def {name}({', '.join(arguments(kernel, layout))}):",
    ]
    lines += ["    " + line for line in shared]
    if layout == "lanes":
        lines += ["    for ch in range(s.shape[0]):", f"        for k in range({lanes}):"]
        indent = "            "
    else:
        lines += ["    for k in range(q.shape[1]):"]
        indent = "        "
    for line in body:
        lines += wrap(line, indent, CONFIG.line_width)
    return "\n".join(lines) + "\n"


@cache
def batched_leg_terms(layout="inner", fastmath=False, lanes=8):
    """The compiled batched leg_terms (exec of batched_source; not cached on disk)."""
    name = (
        f"leg_terms_{layout}{lanes if layout == 'lanes' else ''}{'_fastmath' if fastmath else ''}"
    )
    namespace = {"numba": numba, "np": np}
    source = batched_source(leg_terms_kernel(), name, layout, fastmath, lanes)
    exec(compile(source, f"<{name}>", "exec"), namespace)
    return namespace[name]


# -- compiled loops -------------------------------------------------------------------------
@cache
def _loops():
    """The scalar batch and the timing loops (compiled on first use, not cached on disk)."""
    from stewart_sim.generated import legs_A  # the module of FORM's leg kernels
    from stewart_sim.model.callbacks import kernels_of

    direct_leg_terms = numba.njit(error_model="numpy")(legs_A.leg_terms)

    @numba.njit(error_model="numpy")
    def scalar_batch(form, q, xd, b, gt, platform, leg, i, lengths, J, M, c, G):
        """The generated scalar kernel over B states in the (B, ...) layout, called as the
        product calls it (its C callback, ``form.leg_terms``)."""
        for k in range(q.shape[0]):
            kernels_of(form).leg_terms(
                q[k], xd[k], b, gt, platform, leg, i, lengths[k], J[k], M[k], c[k], G[k]
            )

    # Each loop cycles through R batches of states (q[r]) so that nothing is hoisted out of it.
    @numba.njit(error_model="numpy")
    def time_scalar(n, form, q, xd, b, gt, platform, leg, lengths, J, M, c, G):
        for it in range(n):
            r = it % q.shape[0]
            scalar_batch(form, q[r], xd[r], b, gt, platform, leg, 0, lengths, J, M, c, G)
        return M[0, 0, 0] + c[0, 0] + G[0, 2]

    @numba.njit(error_model="numpy")
    def time_scalar_direct(n, form, q, xd, b, gt, platform, leg, lengths, J, M, c, G):
        """The same with the form's function compiled into the loop (no C callback)."""
        for it in range(n):
            r = it % q.shape[0]
            for k in range(q.shape[1]):
                direct_leg_terms(
                    q[r, k], xd[r, k], b, gt, platform, leg, 0, lengths[k], J[k], M[k], c[k], G[k]
                )
        return M[0, 0, 0] + c[0, 0] + G[0, 2]

    @numba.njit(error_model="numpy")
    def time_inner(kernel, n, q, xd, b, gt, platform, leg, lengths, J, M, c, G):
        for it in range(n):
            r = it % q.shape[0]
            kernel(q[r], xd[r], b, gt, platform, leg, 0, lengths, J, M, c, G)
        return M[0, 0, 0] + c[0, 0] + G[2, 0]

    @numba.njit(error_model="numpy")
    def time_lanes(kernel, n, s, b, gt, platform, leg, lengths, J, t):
        for it in range(n):
            r = it % s.shape[0]
            kernel(s[r], b, gt, platform, leg, 0, lengths, J, t)
        return t[0, 0] + lengths[0, 0, 0]

    return scalar_batch, time_scalar, time_scalar_direct, time_inner, time_lanes


def _lanes(a, W):
    """(B, n) rows of B simulations -> (B / W, n W): chunk ch, row r, lane k at [ch, r W + k]."""
    B, n = a.shape
    return np.ascontiguousarray(a.reshape(B // W, W, n).transpose(0, 2, 1).reshape(B // W, n * W))


def _unlanes(a, W):
    chunks, nW = a.shape
    return a.reshape(chunks, nW // W, W).transpose(0, 2, 1).reshape(chunks * W, nW // W)


def pack(layout, W, q, xd, lengths, J, M, c, G):
    """The per-simulation arguments of a batched kernel from (B, ...) arrays (copies)."""
    if layout == "lanes":
        B = q.shape[0]
        return (
            _lanes(np.hstack([q, xd]), W),
            np.stack([_lanes(lengths[:, [i]], W) for i in range(6)]),
            np.stack([_lanes(J[:, i], W) for i in range(6)]),
            _lanes(np.hstack([M.reshape(B, 36), c, G]), W),
        )
    return tuple(np.ascontiguousarray(np.moveaxis(a, 0, -1)) for a in (q, xd, lengths, J, M, c, G))


def unpack(layout, W, args):
    """(l, J, M, c, G) as (B, ...) arrays from a batched kernel's per-simulation arguments."""
    if layout == "lanes":
        _, lengths, J, t = args
        lengths = np.hstack([_unlanes(a, W) for a in lengths])
        J = np.stack([_unlanes(a, W) for a in J], axis=1)
        t = _unlanes(t, W)
        return lengths, J, t[:, :36].reshape(-1, 6, 6), t[:, 36:42], t[:, 42:]
    return tuple(np.moveaxis(a, -1, 0) for a in args[2:])


def call(kernel, layout, per_simulation, model, i):
    _, b, gt, platform, leg, *_ = model
    if layout == "lanes":
        s, lengths, J, t = per_simulation
        return kernel(s, b, gt, platform, leg, i, lengths, J, t)
    q, xd, lengths, J, M, c, G = per_simulation
    return kernel(q, xd, b, gt, platform, leg, i, lengths, J, M, c, G)


def states(model, B, seed=0):
    """B states: q (B, 9) and xd (B, 6), the benchmarks' random states."""
    from benchmarks import loops
    from stewart_sim.model.sampling import random_state_arrays

    xs, xds = random_state_arrays(seed, model.params.home_pose, B)
    return loops.pose_rows(xs), xds


def check(model, kernel, layout, W=8, B=40, rtol=1e-13):
    """Largest relative difference (per output, to its largest element) between the batched
    kernel and the scalar one: every leg, random states, random accumulators in M, c, G."""
    scalar_batch = _loops()[0]
    form, b, gt, platform, leg, *_ = model.compiled_with(*KERNEL_FIELDS)
    q, xd = states(model, B, seed=1)
    rng = np.random.default_rng(2)
    worst = 0.0
    for i in range(6):
        ref = [
            np.zeros((B, 6)),
            np.zeros((B, 6, 6)),
            rng.normal(size=(B, 6, 6)),
            rng.normal(size=(B, 6)),
            rng.normal(size=(B, 6)),
        ]
        args = pack(layout, W, q, xd, *ref)
        scalar_batch(form, q, xd, b, gt, platform, leg, i, *ref)
        call(kernel, layout, args, model.compiled_with(*KERNEL_FIELDS), i)
        for r, o in zip(ref, unpack(layout, W, args), strict=True):
            assert o.shape == r.shape
            worst = max(worst, np.abs(o - r).max() / np.abs(r).max())
    assert worst <= rtol, (
        f"batched {layout} kernel differs from the scalar one by {worst:.1e} (relative)"
    )
    return worst


# -- what LLVM made of it, and the table --------------------------------------------------
ARITHMETIC = re.compile(r"v?(add|sub|mul|div|sqrt|fn?m(add|sub)\d*)(pd|sd)$")


def vector_arithmetic(dispatcher):
    """Floating-point arithmetic instructions in the compiled kernel's assembly, by kind:
    scalar (``sd``) and packed in xmm / ymm / zmm registers (``pd``)."""
    asm = dispatcher.inspect_asm(dispatcher.signatures[0])
    kinds = Counter()
    for op, operands in re.findall(r"^\s+(v?\w+)\s+([^\n]*)", asm, re.M):
        if ARITHMETIC.match(op):
            kinds[
                "scalar"
                if op.endswith("sd")
                else next(r for r in ("zmm", "ymm", "xmm") if r in operands)
            ] += 1
    return kinds


def per_simulation_ns(model, kernel, layout, B, W=None, evaluations=200_000, R=8):
    """Best time of one leg for one simulation, ns: n batches of B over R batches of states."""
    _, time_scalar, time_scalar_direct, time_inner, time_lanes = _loops()
    form, b, gt, platform, leg, *_ = model.compiled_with(*KERNEL_FIELDS)
    n = max(1, evaluations // B)
    batches = [states(model, B, seed=10 + r) for r in range(R)]
    zeros = (
        np.zeros((B, 6)),
        np.zeros((B, 6, 6)),
        np.zeros((B, 6, 6)),
        np.zeros((B, 6)),
        np.zeros((B, 6)),
    )
    if layout in ("scalar", "direct"):
        q, xd = np.stack([q for q, _ in batches]), np.stack([xd for _, xd in batches])
        loop = time_scalar if layout == "scalar" else time_scalar_direct
        run = lambda k: loop(k, form, q, xd, b, gt, platform, leg, *zeros)  # noqa: E731
    else:
        packed = [pack(layout, W, q, xd, *zeros) for q, xd in batches]
        if layout == "inner":
            q, xd = np.stack([p[0] for p in packed]), np.stack([p[1] for p in packed])
            run = lambda k: time_inner(kernel, k, q, xd, b, gt, platform, leg, *packed[0][2:])  # noqa: E731
        else:
            s = np.stack([p[0] for p in packed])
            run = lambda k: time_lanes(kernel, k, s, b, gt, platform, leg, *packed[0][1:])  # noqa: E731
    run(1)
    return best(lambda: run(n)) / (n * B) * 1e9


def variants():
    """(label, layout, lanes W, fastmath) of the batched kernels measured."""
    return [
        (f"{layout}{W or ''}{' fastmath' if fm else ''}", layout, W, fm)
        for layout, W in (("inner", None), ("lanes", 8), ("lanes", 16))
        for fm in (False, True)
    ]


def run(batches=BATCHES):
    from stewart_sim import Model
    from stewart_sim.presets import paper

    model = Model(*FORM, "lumped", params=paper.params())
    print(
        f"\n== batched leg_terms (batch innermost) against the scalar kernel, {model!r}, one core, "
        f"ns per simulation per leg (best of 5)"
    )
    t0 = time.perf_counter()
    leg_terms_kernel()
    print(f"derivation of the leg kernels: {time.perf_counter() - t0:.1f} s")
    kernels = {}
    for label, layout, W, fm in variants():
        t0 = time.perf_counter()
        kernel = batched_leg_terms(layout, fm, W or 8)
        error = check(model, kernel, layout, W or 8, B=2 * (W or 8))
        kinds = vector_arithmetic(kernel)
        kernels[label] = (kernel, layout, W)
        print(
            f"{label:>16}: compiled in {time.perf_counter() - t0:4.1f} s; largest difference to "
            f"the scalar kernel {error:.1e} (relative); arithmetic instructions: "
            + ", ".join(f"{n} {kind}" for kind, n in sorted(kinds.items()))
        )
    print(f"{'B':>4} {'dispatch':>8} {'legs_A':>8}" + "".join(f" {label:>16}" for label in kernels))
    for B in batches:
        dispatched = per_simulation_ns(model, None, "scalar", B)
        scalar = per_simulation_ns(model, None, "direct", B)
        line = f"{B:>4} {dispatched:8.1f} {scalar:8.1f}"
        for kernel, layout, W in kernels.values():
            if W is not None and B % W:
                line += f" {'-':>16}"
                continue
            t = per_simulation_ns(model, kernel, layout, B, W)
            line += f" {t:8.1f} ({scalar / t:4.2f}x)"
        print(line, flush=True)
    print(
        "dispatch: the C callback form.leg_terms over the B states (the product's call); "
        "legs_A: legs_A.leg_terms compiled into the loop;\n(ratio) = legs_A / batched, > 1: the "
        "batched kernel is faster; '-': B is not a multiple of the lanes W"
    )


if __name__ == "__main__":
    run()
