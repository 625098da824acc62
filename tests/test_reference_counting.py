"""Compiled code without numba's reference counting (core.compiled, ``njit(allocates=False)``):
the steps of a run read and write only the arrays their caller holds, so they are compiled
without the atomic increments and decrements that took about a third of a machine step.  Such a
function holds no counting code, refuses to return arrays, and cannot be an entry; a choice of
``chosen_when_compiled(allocates=False)`` must be one; and a run frees all it allocates."""

import os
import subprocess
import sys
from typing import NamedTuple

import numba
import numpy as np
import pytest
from numba.core import types

from stewart_sim.core.compiled import chosen_when_compiled, holds_arrays, is_none, njit


class _Pair(NamedTuple):
    a: np.ndarray
    b: np.ndarray


@njit(allocates=False, cache=False)
def _first(v):
    return v[0]


def _sum(pair, out):
    """out = a + b[0] where a > 0, else b: arrays of a record used across a loop and a branch,
    where numba cannot prune the counting of their references."""
    a, b = pair
    for i in range(out.shape[0]):
        if a[i] > 0.0:
            out[i] = a[i] + _first(b)
        else:
            out[i] = b[i]


_sum_borrowed = njit(allocates=False, cache=False)(_sum)
_sum_counted = njit(cache=False)(_sum)


@njit(entry=True, cache=False)
def _call_both(pair, out, twin):
    _sum_borrowed(pair, out)
    _sum_counted(pair, twin)


def test_a_function_that_allocates_nothing_counts_no_references():
    """The same code compiled with allocates=False holds no call of numba's reference counting
    (NRT_incref, NRT_decref), where the counted twin holds them, and both give the same numbers."""
    pair = _Pair(np.array([1.0, -2.0, 3.0]), np.array([0.5, 4.0, 6.0]))
    out, twin = np.empty(3), np.empty(3)
    _call_both(pair, out, twin)
    assert out.tolist() == twin.tolist() == [1.5, 4.0, 3.5]
    borrowed = "".join(_sum_borrowed.inspect_llvm().values())
    counted = "".join(_sum_counted.inspect_llvm().values())
    assert "NRT_incref" in counted and "NRT_decref" in counted  # else this test shows nothing
    assert "NRT_incref" not in borrowed and "NRT_decref" not in borrowed


@njit(allocates=False, cache=False)
def _returns_its_argument(a):
    return a


@njit(allocates=False, cache=False)
def _returns_a_view(a):
    return a[1:]


@njit(allocates=False, cache=False)
def _allocates(n):
    return np.empty(n).shape[0]


@njit(entry=True, cache=False)
def _call_returns_its_argument(a):
    return _returns_its_argument(a)[0]


@njit(entry=True, cache=False)
def _call_returns_a_view(a):
    return _returns_a_view(a)[0]


@njit(entry=True, cache=False)
def _call_allocates(n):
    return _allocates(n)


def test_a_function_that_allocates_nothing_refuses_to_return_arrays_or_allocate():
    """Returning an array, even one it was given (which the caller would count as a reference
    it does not hold), is a TypeError naming the function when it compiles; numba itself
    refuses an allocation in it and the return of a view."""
    with pytest.raises(TypeError, match="_returns_its_argument is compiled with njit"):
        _call_returns_its_argument(np.ones(3))
    for call, argument in ((_call_returns_a_view, np.ones(3)), (_call_allocates, 3)):
        with pytest.raises(numba.core.errors.TypingError, match="Only accept returning of array"):
            call(argument)


def test_an_entry_counts_references():
    with pytest.raises(ValueError, match="an entry"):
        njit(entry=True, allocates=False)


@njit(cache=False)
def _counted_choice(x, out):
    out[0] = x


@chosen_when_compiled(lambda x, out: _counted_choice, allocates=False)
def _must_borrow(x, out):
    """out[0] = x, by a choice that must be compiled with allocates=False."""


@njit(entry=True, cache=False)
def _call_must_borrow(x, out):
    _must_borrow(x, out)


def test_a_choice_without_counting_must_be_a_function_that_allocates_nothing():
    with pytest.raises(TypeError, match="_must_borrow: the choice must be compiled with njit"):
        _call_must_borrow(1.0, np.empty(1))
    assert is_none(types.none)


@pytest.mark.parametrize(
    ("numba_type", "expected"),
    [
        (types.float64, False),
        (types.Tuple((types.float64, types.int64)), False),
        (types.float64[:], True),
        (types.Tuple((types.float64, types.float64[:, :])), True),
        (types.optional(types.float64[:]), True),
        (types.ListType(types.float64), True),
    ],
)
def test_holds_arrays(numba_type, expected):
    assert holds_arrays(numba_type) is expected


_RUNS = """
import gc, numpy as np
from numba.core.runtime import rtsys
from stewart_sim import Machine, Model
from stewart_sim.presets import paper
machine = Machine(Model(params=paper.params()), electrical="static")
voltages = np.full((400, 6), 2.0)
machine.simulate(voltages, 1e-4)  # compiled or loaded: its allocations of once are done
for _ in range(3):
    result = machine.simulate(voltages, 1e-4)
    assert np.isfinite(result.x).all()
    del result
    gc.collect()
    stats = rtsys.get_allocation_stats()
    print(stats.mi_alloc - stats.mi_free, stats.mi_alloc)
"""


def test_a_run_frees_every_array_it_allocates():
    """The steps count no references, so none may be left uncounted: after a run's result is
    dropped, numba's runtime holds exactly as many arrays as before it (its meminfo
    allocations minus frees, counted with NUMBA_NRT_STATS=1 in a fresh interpreter), run after
    run, while each run allocates."""
    done = subprocess.run(
        [sys.executable, "-c", _RUNS],
        env={**os.environ, "NUMBA_NRT_STATS": "1"},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    rows = [[int(n) for n in line.split()] for line in done.stdout.splitlines()]
    held, allocated = [row[0] for row in rows], [row[1] for row in rows]
    assert len(held) == 3 and len(set(held)) == 1, done.stdout
    assert allocated[0] < allocated[1] < allocated[2], done.stdout
