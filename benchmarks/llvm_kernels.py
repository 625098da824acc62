"""A generated kernel compiled by LLVM alone against numba's compile of it: a measurement.

Question (issue 16, section 1): a first run waits for numba to compile the generated kernels,
about 4 ms per operation, nearly all of it numba's front end (typing and lowering), not LLVM.
What would the same kernel cost if its LLVM IR were written directly and compiled with
llvmlite (which numba itself uses), and would its numbers be the same to the bit?

The prototype below reads a kernel of generated/ (assignments of sums, products, quotients,
negations, ``np.sqrt`` and ``** 3`` of scalars and of array elements, and the lanes kernels'
``for i in range(n)`` loops) and writes one LLVM instruction per operation, in the order of
the source, with no fast-math flags (so LLVM may not reassociate or fuse), then optimizes it at
O3 and compiles it.  Its arguments are plain pointers (the product would take
numba's array structs, as the C callbacks do).  ``run()`` prints, per kernel, the operations,
the LLVM compile time, the cold compile time of the product's C callback (numba, an empty
cache) and how many of 200 random evaluations differ from numba's compile of the same source
in any bit; then ``leg_jacobian`` in the C callbacks' calling convention takes the place of
the product's in a form's kernels, and ``jacobian_at`` is compared; and ``legs_machine_terms``
so is timed in the product's compiled loop against numba's.  Nothing here is used by the
product.  Run with ``python -m benchmarks.llvm_kernels``.
"""

import ast
import ctypes
import inspect
import os
import re
import struct
import subprocess
import sys
import tempfile
import time

import llvmlite.binding as llvm
import numba
import numpy as np

SHAPES = {
    "q": (9,),
    "xd": (6,),
    "b": (6, 3),
    "gt": (6, 3),
    "platform": (5,),
    "leg": (5,),
    "l": (6,),
    "J": (6, 6),
    "jdot_xd": (6,),
    "Jd": (6, 6),
    "M": (6, 6),
    "c": (6,),
    "G": (6,),
    "V": (6, 6),
    "lanes": (384,),
}
"""The shape of each array argument of the per-leg kernels, by its name."""
KERNELS = (
    "leg_jacobian",
    "leg_jacobian_dot",
    "leg_terms",
    "leg_machine_terms",
    "legs_machine_terms",
)
"""The kernels measured (of generated/legs_B_paper.py): per leg, and the six legs in lanes."""
OPERATIONS = {ast.Add: "fadd", ast.Sub: "fsub", ast.Mult: "fmul", ast.Div: "fdiv"}
INTEGER_OPERATIONS = {ast.Add: "add", ast.Sub: "sub", ast.Mult: "mul"}


class _Emitter:
    """LLVM IR of a kernel: one instruction per operation, in source order; ``for i in
    range(n)`` loops (the lanes kernels) become counted loops."""

    def __init__(self):
        self.lines, self.values, self.integers, self.count, self.block = [], {}, {}, 0, "entry"

    def new(self, instruction):
        self.count += 1
        name = f"%v{self.count}"
        self.lines.append(f"  {name} = {instruction}")
        return name

    def integer(self, node):
        """An index: a literal, a loop's variable (or leg ``i``), sums, products, ``min``."""
        if isinstance(node, ast.Constant):
            return str(node.value)
        if isinstance(node, ast.Name):
            return self.integers.get(node.id, f"%{node.id}")
        if isinstance(node, ast.BinOp):
            a, b = self.integer(node.left), self.integer(node.right)
            return self.new(f"{INTEGER_OPERATIONS[type(node.op)]} i64 {a}, {b}")
        if isinstance(node, ast.Call) and ast.unparse(node.func) == "min":
            a, b = (self.integer(arg) for arg in node.args)
            return self.new(f"select i1 {self.new(f'icmp slt i64 {a}, {b}')}, i64 {a}, i64 {b}")
        raise NotImplementedError(ast.unparse(node))

    def element(self, node):
        """A pointer to the array element ``node`` (a Subscript) reads or writes."""
        array = node.value.id
        shape = SHAPES[array]
        indices = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        offset = None
        for k, index in enumerate(indices):
            stride = int(np.prod(shape[k + 1 :]))
            at = self.integer(index)
            if stride != 1:
                at = self.new(f"mul i64 {at}, {stride}")
            offset = at if offset is None else self.new(f"add i64 {offset}, {at}")
        return self.new(f"getelementptr double, ptr %{array}, i64 {offset}")

    def value(self, node):
        if isinstance(node, ast.Name):
            return self.values[node.id]
        if isinstance(node, ast.Constant):
            bits = struct.unpack("<Q", struct.pack("<d", float(node.value)))[0]
            return f"0x{bits:016X}"  # the double exactly
        if isinstance(node, ast.Subscript):
            return self.new(f"load double, ptr {self.element(node)}")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return self.new(f"fneg double {self.value(node.operand)}")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            if node.right.value != 3:
                raise NotImplementedError(ast.unparse(node))
            a = self.value(node.left)  # numba's a ** 3: a * (a * a)
            return self.new(f"fmul double {a}, {self.new(f'fmul double {a}, {a}')}")
        if isinstance(node, ast.BinOp):
            a, b = self.value(node.left), self.value(node.right)
            return self.new(f"{OPERATIONS[type(node.op)]} double {a}, {b}")
        if isinstance(node, ast.Call) and ast.unparse(node.func) == "np.sqrt":
            return self.new(f"call double @llvm.sqrt.f64(double {self.value(node.args[0])})")
        raise NotImplementedError(ast.unparse(node))

    def loop(self, node):
        """``for <name> in range(<n>)``: a counted loop, its temporaries its own."""
        self.count += 1
        label, index = f"loop{self.count}", f"%i{self.count}"
        self.lines += [f"  br label %{label}", f"{label}:"]
        self.lines.append(f"  {index} = phi i64 [0, %{self.block}], [{index}.next, %{label}]")
        outer = dict(self.values)
        self.integers[node.target.id] = index
        for statement in node.body:
            self.statement(statement)
        self.values = outer
        self.lines += [
            f"  {index}.next = add i64 {index}, 1",
            f"  %more{self.count} = icmp slt i64 {index}.next, {node.iter.args[0].value}",
            f"  br i1 %more{self.count}, label %{label}, label %after.{label}",
            f"after.{label}:",
        ]
        self.block = f"after.{label}"

    def statement(self, node):
        if isinstance(node, ast.Expr):  # the docstring
            return
        if isinstance(node, ast.For):
            self.loop(node)
        elif isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            self.values[node.targets[0].id] = self.value(node.value)
        elif isinstance(node, ast.Assign):
            value = self.value(node.value)
            self.lines.append(f"  store double {value}, ptr {self.element(node.targets[0])}")
        elif isinstance(node, ast.AugAssign) and isinstance(node.op, ast.Add):
            at = self.element(node.target)
            old = self.new(f"load double, ptr {at}")
            total = self.new(f"fadd double {old}, {self.value(node.value)}")
            self.lines.append(f"  store double {total}, ptr {at}")
        else:
            raise NotImplementedError(ast.unparse(node))


def kernel_ir(function):
    """(LLVM IR of ``function``, its argument names, its count of arithmetic operations)."""
    tree = ast.parse(inspect.getsource(function)).body[0]
    names = [a.arg for a in tree.args.args]
    emitter = _Emitter()
    for node in tree.body:
        emitter.statement(node)
    arguments = ", ".join("i64 %i" if name == "i" else f"ptr %{name}" for name in names)
    body = "\n".join(emitter.lines)
    ir = (
        "declare double @llvm.sqrt.f64(double)\n"
        f"define void @kernel({arguments}) {{\nentry:\n{body}\n  ret void\n}}\n"
    )
    operations = len(re.findall(r"= (fadd|fsub|fmul|fdiv|fneg|call)", ir))
    return ir, names, operations


def with_callback_abi(ir, names):
    """The kernel's IR with the C callbacks' calling convention (numba's ``cfunc``): each array
    an argument of numba's array struct by value, ``{meminfo, parent, nitems, itemsize, data,
    shape, strides}``, whose data pointer it reads, and a pointer returned (null)."""
    params, unpack = [], []
    for name in names:
        if name == "i":
            params.append("i64 %i")
            continue
        rank = len(SHAPES[name])
        array = f"{{ ptr, ptr, i64, i64, ptr, [{rank} x i64], [{rank} x i64] }}"
        params.append(f"{array} %{name}.array")
        unpack.append(f"%{name} = extractvalue {array} %{name}.array, 4")
    head, body = ir.split("entry:\n", 1)
    head = head.split("define void @kernel(")[0] + f"define ptr @kernel({', '.join(params)}) {{\n"
    body = body.replace("  ret void\n}", "  ret ptr null\n}")
    return head + "entry:\n  " + "\n  ".join(unpack) + "\n" + body


def _swapped_in(field, address):
    """(the B/paper model, its CompiledModel with ``field`` compiled, the same with the kernel at
    ``address`` in the place of ``field``'s in its form's kernels)."""
    from stewart_sim import Model
    from stewart_sim.model.kernels import KERNEL_FIELDS
    from stewart_sim.presets import paper

    model = Model("B", "paper", params=paper.params())
    compiled = model.compiled_with(field)
    form = compiled.form.copy()
    form[KERNEL_FIELDS.index(field)] = address
    form.setflags(write=False)
    return model, compiled, compiled._replace(form=form)


def differing_in_the_product(address, poses=100):
    """How many of ``poses`` random poses give other leg lengths or Jacobian, in any bit, when
    the LLVM ``leg_jacobian`` at ``address`` (the C callbacks' convention) takes the place of the
    product's in a form's kernels (``CompiledModel.form``) and ``jacobian_at`` calls it."""
    from stewart_sim.model import mechanics

    model, compiled, swapped = _swapped_in("leg_jacobian", address)
    rng = np.random.default_rng(2)
    count = 0
    for _ in range(poses):
        x = np.asarray(model.params.home_pose) + rng.uniform(-0.02, 0.02, 6)
        theirs, ours = mechanics.jacobian_at(compiled, x), mechanics.jacobian_at(swapped, x)
        count += not all(np.array_equal(a, b) for a, b in zip(theirs, ours, strict=True))
    return count


def times_in_the_product(address, n=20000):
    """(numba's, the LLVM kernel's) time per call of ``legs_machine_terms``, us, the LLVM one at
    ``address`` (the C callbacks' convention) in a form's kernels, in the product's compiled
    loop of ``benchmarks.loops`` over 64 states, best of alternating rounds."""
    from benchmarks import loops
    from benchmarks.timing import best

    model, compiled, swapped = _swapped_in("legs_machine_terms", address)
    rng = np.random.default_rng(3)
    xs = np.asarray(model.params.home_pose) + rng.uniform(-0.01, 0.01, (64, 6))
    qs, xds = loops.pose_rows(xs), rng.uniform(-0.1, 0.1, (64, 6))
    if loops.time_legs_kernel(compiled, 100, qs, xds) != loops.time_legs_kernel(
        swapped, 100, qs, xds
    ):
        raise AssertionError("the LLVM legs_machine_terms gives other numbers in the product")
    theirs, ours = [], []
    for _ in range(3):
        theirs.append(best(lambda: loops.time_legs_kernel(compiled, n, qs, xds)) / n * 1e6)
        ours.append(best(lambda: loops.time_legs_kernel(swapped, n, qs, xds)) / n * 1e6)
    return min(theirs), min(ours)


def compile_ir(ir):
    """(the compiled function's address, its engine, seconds): parsed, O3, compiled."""
    llvm.initialize_native_target()
    llvm.initialize_native_asmprinter()
    t0 = time.perf_counter()
    module = llvm.parse_assembly(ir)
    module.verify()
    machine = llvm.Target.from_default_triple().create_target_machine(
        cpu=llvm.get_host_cpu_name(), features=llvm.get_host_cpu_features().flatten(), opt=3
    )
    builder = llvm.create_pass_builder(machine, llvm.create_pipeline_tuning_options(speed_level=3))
    builder.getModulePassManager().run(module, builder)
    engine = llvm.create_mcjit_compiler(module, machine)
    engine.finalize_object()
    return engine.get_function_address("kernel"), engine, time.perf_counter() - t0


_CALLBACK_COMPILE = (
    "import sys, time; from stewart_sim.model import callbacks; "
    "c = callbacks._unloaded('legs_B_paper', sys.argv[1]); "
    "t = time.perf_counter(); c.compile(); print(time.perf_counter() - t)"
)


def callback_compile_seconds(field):
    """The product's cold compile of the kernel's C callback, in a fresh process and cache."""
    with tempfile.TemporaryDirectory() as cache:
        done = subprocess.run(
            [sys.executable, "-c", _CALLBACK_COMPILE, field],
            env={**os.environ, "STEWART_SIM_CACHE_DIR": cache},
            capture_output=True,
            text=True,
            check=True,
        )
    return float(done.stdout.split()[-1])


def differing(function, names, address, trials=200):
    """How many of ``trials`` random evaluations differ, in any bit of any output, between
    numba's compile of ``function`` and the LLVM kernel at ``address``."""
    compiled = numba.njit(error_model="numpy")(function)
    kernel = ctypes.CFUNCTYPE(
        None, *(ctypes.c_int64 if n == "i" else ctypes.c_void_p for n in names)
    )(address)
    rng = np.random.default_rng(1)
    angles = rng.uniform(-0.3, 0.3, 3)
    count = 0
    for trial in range(trials):
        arrays = {n: rng.uniform(-1.0, 1.0, SHAPES[n]) for n in names if n != "i"}
        arrays["q"][2] = 0.3 + 0.1 * rng.random()
        arrays["q"][3:] = np.ravel([(np.sin(a), np.cos(a)) for a in angles + 0.1 * trial])
        ours = {n: a.copy() for n, a in arrays.items()}
        leg = trial % 6
        compiled(*(leg if n == "i" else arrays[n] for n in names))
        kernel(*(leg if n == "i" else ours[n].ctypes.data for n in names))
        count += any(not np.array_equal(arrays[n], ours[n], equal_nan=True) for n in arrays)
    return count


def run():
    from stewart_sim.generated import legs_B_paper

    print("\n== a generated kernel (legs_B_paper) compiled by LLVM alone against numba")
    for field in KERNELS:
        function = getattr(legs_B_paper, field)
        ir, names, operations = kernel_ir(function)
        address, engine, seconds = compile_ir(ir)
        callback = callback_compile_seconds(field)
        differ = differing(function, names, address)
        print(
            f"{field:>18}: {operations:5d} operations, LLVM IR -> O3 code {seconds:.3f} s, "
            f"numba's C callback cold {callback:.2f} s ({callback / seconds:.0f}x); "
            f"{differ} of 200 random evaluations differ in any bit"
        )
        del engine
    ir, names, _ = kernel_ir(legs_B_paper.leg_jacobian)
    address, engine, _ = compile_ir(with_callback_abi(ir, names))
    print(
        "leg_jacobian in the C callbacks' convention, in a form's kernels: jacobian_at differs "
        f"in any bit at {differing_in_the_product(address)} of 100 random poses"
    )
    ir, names, _ = kernel_ir(legs_B_paper.legs_machine_terms)
    address, engine, _ = compile_ir(with_callback_abi(ir, names))
    theirs, ours = times_in_the_product(address)
    print(
        f"legs_machine_terms in a form's kernels, per call in a compiled loop: numba's {theirs:.2f}"
        f" us, LLVM's {ours:.2f} us (the same sums)"
    )


if __name__ == "__main__":
    run()
