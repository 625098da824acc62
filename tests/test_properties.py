"""Property-based tests of every public entry point: a finite answer or a clear error.

The property, for every public function, method and constructor of ``stewart_sim`` that takes
numbers (``Model`` and its methods, ``Machine`` and its methods, ``Params``, ``LegLoop``,
``UserController`` and its gains, ``Start`` and ``RunOptions`` through the runs,
``analysis.metrics.cost``), whatever it is given:

* it returns a finite answer: every number in what it returns (recursing into tuples, lists,
  dicts and ``SimulationResult``) is a real number and finite -- never NaN, never inf, never a
  complex or object array; or
* it raises a *clear error*: a ``ValueError`` (a bad argument; ``ArgumentError`` is one) or a
  ``FloatingPointError`` (a computation that left the finite numbers; ``NonFiniteError`` and
  ``SimulationError`` are), with a non-empty message.

Anything else is a failure: NaN or inf returned (it would flow silently into results, files
and plots), a ``TypeError``, ``IndexError``, ``ZeroDivisionError``, ``OverflowError``,
``MemoryError`` or ``SystemError`` out of Python or numpy (the caller cannot tell a bad
argument from a bug, and the message names no argument), or any numba error, even one that
subclasses ValueError (an argument reached compiled code unchecked).

Why: the package promises "nothing silent" (``core.checks.finite_result``: no public function
returns NaN or inf) and refusals that name the argument.  Example-based tests check the inputs
someone thought of; these draw each argument either valid (poses within +-30 mm and +-20 deg
of home or anywhere in a wide box, rates of a few m/s or rad/s, in any container: list,
tuple, float32, int, long double, strided, Fortran order) or bad: extreme magnitudes (1e200,
1.7e308, 1e-300, 5e-324, 0), NaN and inf, wrong shapes ((5,), (7,), (6, 1), (2, 6), empty),
wrong types (bool, complex, string, datetime, object and structured arrays, None, Python ints
too large for a float, lists of strings, ragged lists).  Most calls get one or two bad
arguments among good ones, so that a bad value reaches the deep code paths rather than being
refused by the first check.  ``test_known_inputs`` replays inputs that broke the property once,
whatever the random search draws.

Runs are reproducible (derandomize=True, no example database) and bounded (50 to 100
examples per entry point, 10 per Params field in ``test_extreme_params``, at most 20 compiled
steps per run): about 20 CPU seconds once numba's cache is warm.  Every value a strategy draws
must reach compiled code with the types the rest of the suite uses (a new type signature is a
fresh compile of tens of seconds).  A failure is a bug in the library, not in this file: keep
the test strict.
"""

import dataclasses
import math
from typing import NamedTuple

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from stewart_sim import Machine, Model, Params, RunOptions, Start
from stewart_sim.analysis.metrics import cost
from stewart_sim.machine.controllers import LegLoop, UserController
from stewart_sim.machine.machine import SimulationResult
from stewart_sim.model.kernels import FORMS
from stewart_sim.model.legs import LEG_MODELS
from stewart_sim.presets import paper

# -- the property ------------------------------------------------------------------------

CLEAR_ERRORS = (ValueError, FloatingPointError)
"""What a refusal may raise (ArgumentError is a ValueError, NonFiniteError and SimulationError
FloatingPointErrors, LinAlgError a ValueError)."""
RETURNED_OBJECTS = (Model, Machine, Params, LegLoop)
"""Constructors return these: they hold no results of their own to check."""


def _check_finite(value, path):
    """AssertionError unless every number in ``value`` is real and finite."""
    if isinstance(value, SimulationResult):
        for name, array in value.arrays().items():
            _check_finite(array, f"{path}.{name}")
        _check_finite(value.events, f"{path}.events")
    elif isinstance(value, (tuple, list)):
        for k, item in enumerate(value):
            _check_finite(item, f"{path}[{k}]")
    elif isinstance(value, dict):
        for key, item in value.items():
            _check_finite(item, f"{path}[{key!r}]")
    elif isinstance(value, UserController):
        _check_finite(value.gains, f"{path}.gains")
    elif isinstance(value, RETURNED_OBJECTS):
        pass
    elif isinstance(value, np.ndarray):
        assert value.dtype.kind in "fiu", (
            f"{path} is a {value.dtype} array, not real numbers: {value!r}"
        )
        assert np.isfinite(value).all(), f"{path} is not finite: {value!r}"
    elif isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        pass
    elif isinstance(value, (float, np.floating)):
        assert math.isfinite(value), f"{path} is not finite: {value!r}"
    else:
        raise AssertionError(f"{path} is of unexpected type {type(value).__name__}: {value!r}")


def assert_finite_or_clear_error(call, what="the call"):
    """Run ``call()``: return its result if every number in it is finite, None if it raised a
    clear error (ValueError or FloatingPointError with a message, not from numba); anything
    else is an AssertionError naming ``what``, chained to the original exception (so that
    hypothesis reports each kind of failure on its own)."""
    try:
        result = call()
    except CLEAR_ERRORS as error:
        if type(error).__module__.startswith("numba"):
            raise AssertionError(
                f"{what}: numba error {type(error).__qualname__} escaped: {error}"
            ) from error
        if not str(error).strip():
            raise AssertionError(f"{what}: {type(error).__name__} with an empty message") from error
        return None
    except Exception as error:  # noqa: BLE001 (the point: any other exception is a failure)
        raise AssertionError(
            f"{what}: unexpected {type(error).__module__}.{type(error).__qualname__}: "
            f"{str(error)[:300]}"
        ) from error
    _check_finite(result, f"{what}: the result")
    return result


# -- the objects under test, built once ----------------------------------------------------

PAPER = paper.params()
MODELS = {(j, w, legs): Model(j, w, legs, params=PAPER) for j, w in FORMS for legs in LEG_MODELS}
MACHINES = {
    "static A exact lumped": Machine(MODELS["A", "exact", "lumped"], electrical="static"),
    "static B paper two_mass": Machine(MODELS["B", "paper", "two_mass"], electrical="static"),
    "dynamic A paper massless": Machine(MODELS["A", "paper", "massless"], electrical="dynamic"),
}
MODEL = MODELS["A", "exact", "lumped"]
MACHINE = MACHINES["static A exact lumped"]
HOME = PAPER.home_pose
HOME_LENGTHS = MODEL.leg_lengths(HOME)

SETTINGS = settings(
    deadline=None,
    derandomize=True,
    database=None,
    print_blob=False,
    phases=(Phase.explicit, Phase.generate, Phase.shrink),  # no explain: it costs minutes
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.large_base_example,
        HealthCheck.filter_too_much,
    ],
)


def bounded(n):
    return settings(SETTINGS, max_examples=n)


models = st.sampled_from(sorted(MODELS)).map(MODELS.__getitem__)
machines = st.sampled_from(sorted(MACHINES)).map(MACHINES.__getitem__)

# -- values ------------------------------------------------------------------------------

NAN, INF = math.nan, math.inf
FINITE_EXTREMES = (
    0.0,
    -0.0,
    5e-324,
    -5e-324,
    1e-300,
    -1e-300,
    1e150,
    -1e150,
    1e200,
    -1e200,
    1.7e308,
    -1.7e308,
)
NON_FINITE = (NAN, INF, -INF)
special_floats = st.one_of(
    st.sampled_from(FINITE_EXTREMES), st.sampled_from(FINITE_EXTREMES), st.sampled_from(NON_FINITE)
)
SCALES = (0.0, -1.0, 1e-300, 1e150, 1e200, 1e300, -1e300)
ANGLE = math.radians(20.0)


def vectors(*entries):
    """A float array, one entry per strategy."""
    return st.tuples(*entries).map(lambda t: np.array(t, dtype=float))


def row_arrays(row, min_rows=1, max_rows=20):
    return st.lists(row, min_size=min_rows, max_size=max_rows).map(
        lambda rs: np.array(rs).reshape(-1, 6)
    )


near_home_poses = vectors(
    *[st.floats(-0.03, 0.03)] * 2, st.floats(0.22, 0.28), *[st.floats(-ANGLE, ANGLE)] * 3
)
wide_poses = vectors(*[st.floats(-1.0, 1.0)] * 2, st.floats(-0.5, 1.5), *[st.floats(-7.0, 7.0)] * 3)
"""Anywhere: out of reach, below the base, at the gimbal lock, near singularities (refusals)."""
poses = st.one_of(near_home_poses, near_home_poses, wide_poses)
rates = vectors(*[st.floats(-3.0, 3.0)] * 6)
forces = vectors(*[st.floats(-3000.0, 3000.0)] * 6)
accelerations = vectors(*[st.floats(-100.0, 100.0)] * 6)
voltages = vectors(*[st.floats(-60.0, 60.0)] * 6)
currents = vectors(*[st.floats(-10.0, 10.0)] * 6)
leg_lengths = vectors(*[st.floats(0.25, 0.285)] * 6)


@st.composite
def spoiled(draw, valid):
    """A valid array with one to three entries replaced by extreme or non-finite values, or all
    of it scaled to an extreme magnitude."""
    arr = np.array(draw(valid), dtype=float)
    if arr.size == 0:
        return arr
    if draw(st.integers(0, 3)) == 0:
        with np.errstate(over="ignore", under="ignore"):
            return arr * draw(st.sampled_from(SCALES))
    for k in draw(st.lists(st.integers(0, arr.size - 1), min_size=1, max_size=3, unique=True)):
        arr.flat[k] = draw(special_floats)
    return arr


def _present(arr, how):
    """The same numbers in another container, dtype or memory layout."""
    if how == "list":
        return arr.tolist()
    if how == "tuple":
        return tuple(arr.tolist()) if arr.ndim == 1 else tuple(map(tuple, arr.tolist()))
    if how == "float32":
        with np.errstate(over="ignore", invalid="ignore"):
            return arr.astype(np.float32)
    if how == "int64":
        with np.errstate(invalid="ignore"):
            return arr.astype(np.int64)
    if how == "longdouble":
        return arr.astype(np.longdouble)
    if how == "strided":
        wide = np.zeros(arr.shape[:-1] + (2 * arr.shape[-1],))
        wide[..., ::2] = arr
        return wide[..., ::2]
    if how == "fortran":
        return np.asfortranarray(arr)
    return arr


def presented(arrays):
    return st.tuples(
        arrays,
        st.sampled_from(
            ["array", "list", "tuple", "float32", "int64", "longdouble", "strided", "fortran"]
        ),
    ).map(lambda t: _present(*t))


WRONG_SHAPES = [
    (),
    (0,),
    (1,),
    (5,),
    (7,),
    (6, 1),
    (1, 6),
    (2, 6),
    (3, 2),
    (6, 6),
    (0, 6),
    (2, 3, 6),
    (29,),
    (30, 1),
]
any_floats = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.just(np.True_),
    st.just(Ellipsis),
    st.just(object()),
    st.just({}),
    st.just({"x": 1.0}),
    st.just({1.0, 2.0}),
    st.just(slice(None)),
    st.just(b"\x00" * 6),
    st.sampled_from(["", "abc", "0.25", "nan", "1e200"]),
    st.integers(-(10**6), 10**6),
    any_floats,
    st.complex_numbers(),
    st.just(10**400),
    st.just(-(10**400)),
    st.just([10**400] * 6),
    st.just([0.0, [0.0], 0.25, 0.0, 0.0, 0.0]),
    st.just([[0.0] * 6, [0.0] * 5]),
    st.lists(st.sampled_from(["a", "1.0", ""]), min_size=6, max_size=6),
    st.lists(st.sampled_from([0.25, None, "a", 1, [1.0]]), min_size=6, max_size=6).map(
        lambda v: np.array(v, dtype=object)
    ),
    hnp.arrays(np.bool_, st.sampled_from([(6,), (2, 6), (30,)])),
    hnp.arrays(
        np.complex128,
        st.sampled_from([(6,), (2, 6), (30,)]),
        elements=st.complex_numbers(max_magnitude=1),
    ),
    hnp.arrays(np.dtype("U3"), st.sampled_from([(6,), (2, 6)])),
    st.just(np.zeros(6, dtype="datetime64[s]")),
    st.just(np.zeros(6, dtype="timedelta64[s]")),
    st.just(np.zeros(6, dtype=[("a", float)])),
    hnp.arrays(np.float64, st.sampled_from(WRONG_SHAPES), elements=any_floats),
)
"""Never a valid argument where an array of numbers is expected."""


class Arg(NamedTuple):
    """The good and the bad values of one argument."""

    good: st.SearchStrategy
    bad: st.SearchStrategy


def array_arg(valid, good_extra=None, bad_extra=None):
    """An array argument: valid values in any container; bad ones spoiled, or junk."""
    good = st.one_of(
        valid, valid, presented(valid), *([good_extra] if good_extra is not None else [])
    )
    bad = st.one_of(
        spoiled(valid),
        presented(spoiled(valid)),
        junk,
        *([bad_extra] if bad_extra is not None else []),
    )
    return Arg(good, bad)


@st.composite
def calls(draw, **args):
    """Keyword arguments, each good except none, one or two of them (chosen at random)."""
    names = list(args)
    n_bad = min(draw(st.sampled_from([1, 1, 1, 0, 2])), len(names))
    bad = draw(st.lists(st.sampled_from(names), min_size=n_bad, max_size=n_bad, unique=True))
    return {name: draw(args[name].bad if name in bad else args[name].good) for name in names}


BAD_DTS = [
    0,
    0.0,
    -0.0,
    -5e-4,
    NAN,
    INF,
    -INF,
    5e-324,
    1e-300,
    1.0,
    1e200,
    1.7e308,
    10**400,
    -(10**400),
    True,
    False,
    None,
    "5e-4",
    b"1",
    1 + 0j,
    [5e-4],
    (5e-4,),
    np.array(5e-4),
    np.array([5e-4]),
    np.bool_(True),
    {},
    object(),
]
BAD_COUNTS = [
    -1,
    -(10**400),
    1.5,
    3.0,
    True,
    False,
    None,
    "3",
    [3],
    (3,),
    np.float64(3.0),
    np.array(3),
    np.array([3]),
    np.bool_(True),
    1 + 0j,
    NAN,
    INF,
    10**13,
    2**62,
    2**63,
    2**64,
    10**400,
    {},
    object(),
]
"""Step and record counts: 10**13 and more steps can never be allocated (never a real run)."""
counts = Arg(
    st.one_of(st.integers(0, 20), st.sampled_from([np.int64(3), np.int32(2), np.uint8(1)])),
    st.sampled_from(BAD_COUNTS),
)
positive_counts = Arg(
    st.one_of(st.integers(1, 20), st.sampled_from([np.int64(3), np.uint8(1)])),
    st.sampled_from([0, *BAD_COUNTS]),
)
run_record_every = Arg(st.one_of(st.integers(1, 20), st.just(np.int64(3))), positive_counts.bad)
"""record_every of a run: as positive_counts without np.uint8, which reaches the compiled loop
as a uint8 and costs a fresh compile of it (tens of seconds) for the same numbers: see
test_integer_types_reach_the_compiled_loop_as_int64 (a source issue; put np.uint8 back when
that test passes)."""
model_dts = Arg(
    st.one_of(
        st.floats(1e-5, 1e-3),
        st.sampled_from(
            [np.float32(5e-4), np.float64(2e-4), np.longdouble(5e-4), np.int64(0) + 1e-4]
        ),
    ),
    st.sampled_from(BAD_DTS),
)
machine_dts = Arg(
    st.one_of(
        st.floats(1e-5, 1e-4), st.sampled_from([5e-4, 1e-3, np.float32(5e-5), np.float64(2e-5)])
    ),
    st.sampled_from(BAD_DTS),
)
"""Up to 1e-3 s: the static machines take all of them, the dynamic one refuses the larger ones."""

# -- Model -------------------------------------------------------------------------------

bad_names = st.one_of(
    st.sampled_from(["", "a", " A", "A ", "LUMPED", "Exact", "lumped\x00"]),
    junk,
    st.just(["A"]),
    st.just(("A",)),
    st.just(np.array(["A"])),
    st.just(np.str_("C")),
)


@bounded(60)
@given(
    a=calls(
        jacobian=Arg(st.sampled_from(["A", "B", np.str_("A")]), bad_names),
        angular_velocity=Arg(st.sampled_from(["exact", "paper"]), bad_names),
        legs=Arg(st.sampled_from(sorted(LEG_MODELS)), bad_names),
        params=Arg(
            st.just(PAPER),
            st.one_of(
                junk, st.sampled_from([None, Params, dataclasses.asdict(PAPER), MODEL, "paper"])
            ),
        ),
    )
)
def test_model_construction(a):
    """Model(jacobian, angular_velocity, legs, params=) (params required: None is a bad one)."""
    assert_finite_or_clear_error(lambda: Model(**a))


POSE = array_arg(poses)
RATE = array_arg(rates)


@pytest.mark.parametrize(
    "method", ["leg_lengths", "jacobian", "mass_matrix", "gravity", "conditioning"]
)
@bounded(50)
@given(model=models, a=calls(x=POSE))
def test_model_pose_methods(method, model, a):
    """Methods of one pose x (6,)."""
    assert_finite_or_clear_error(lambda: getattr(model, method)(a["x"]), method)


@bounded(50)
@given(model=models, a=calls(xs=array_arg(row_arrays(poses, 0, 5))))
def test_leg_lengths_of_rows(model, a):
    """leg_lengths of an (n, 6) array of poses, n from 0 to 5."""
    result = assert_finite_or_clear_error(lambda: model.leg_lengths(a["xs"]), "leg_lengths")
    if result is not None:
        assert result.shape == np.shape(a["xs"])


@pytest.mark.parametrize("method", ["jacobian_dot", "coriolis_matrix", "coriolis_vector", "energy"])
@bounded(50)
@given(model=models, a=calls(x=POSE, xd=RATE))
def test_model_state_methods(method, model, a):
    """Methods of a state (x, xd)."""
    assert_finite_or_clear_error(lambda: getattr(model, method)(a["x"], a["xd"]), method)


@bounded(60)
@given(model=models, a=calls(x=POSE, xd=RATE, forces=array_arg(forces)))
def test_forward_dynamics(model, a):
    """forward_dynamics(x, xd, forces)."""
    assert_finite_or_clear_error(lambda: model.forward_dynamics(**a), "forward_dynamics")


@bounded(60)
@given(model=models, a=calls(x=POSE, xd=RATE, xdd=array_arg(accelerations)))
def test_inverse_dynamics(model, a):
    """inverse_dynamics(x, xd, xdd)."""
    assert_finite_or_clear_error(lambda: model.inverse_dynamics(**a), "inverse_dynamics")


@bounded(60)
@given(
    model=models, a=calls(x0=POSE, xd0=RATE, forces=array_arg(forces), dt=model_dts, n_steps=counts)
)
def test_model_rk4(model, a):
    """rk4(x0, xd0, forces, dt, n_steps), at most 20 steps."""
    result = assert_finite_or_clear_error(lambda: model.rk4(**a), "rk4")
    if result is not None:
        assert result[0].shape == result[1].shape == (a["n_steps"] + 1, 6)


# -- Params ------------------------------------------------------------------------------

FIELDS = [f.name for f in dataclasses.fields(Params)]
SHAPES = {"base_joints": (6, 3), "platform_joints": (6, 3), "platform_inertia": (3,)}
values = st.one_of(
    special_floats,
    any_floats,
    st.integers(-(10**6), 10**6),
    st.just(10**400),
    st.just(-(10**400)),
    st.booleans(),
    st.just(np.False_),
    st.none(),
    st.sampled_from(["", "1.0", "abc"]),
    st.just(b"1.0"),
    st.complex_numbers(),
    st.just(1 + 0j),
    st.just(object()),
    st.just({}),
    hnp.arrays(
        np.float64,
        st.sampled_from([(), (1,), (3,), (6, 3), (3, 6), (6, 3, 1), (0,), (0, 3)]),
        elements=any_floats,
    ),
    hnp.arrays(np.float64, st.sampled_from([(3,), (6, 3)]), elements=st.floats(-1.0, 1.0)),
    hnp.arrays(np.bool_, st.sampled_from([(3,), (6, 3)])),
    hnp.arrays(
        np.complex128, st.sampled_from([(3,), (6, 3)]), elements=st.complex_numbers(max_magnitude=1)
    ),
    st.just([1.0, 2.0, [3.0]]),
    st.just([10**400] * 3),
    st.just(["1", "2", "3"]),
    st.just(np.array([1.0, None, 2.0], dtype=object)),
)


@bounded(100)
@given(field=st.sampled_from(FIELDS), value=values)
def test_params_replace(field, value):
    """dataclasses.replace(paper.params(), field=value) with any value."""
    assert_finite_or_clear_error(
        lambda: dataclasses.replace(PAPER, **{field: value}), f"Params.{field}"
    )


EXTREME_SCALES = [0.0, 5e-324, 1e-300, 1e-150, 1e-30, 1e30, 1e150, 1e200, 1e300, 1.7e308]
XD, F = np.full(6, 0.1), np.full(6, 10.0)
ON_THE_MODEL = {
    "leg_lengths": lambda m, x: m.leg_lengths(x),
    "jacobian": lambda m, x: m.jacobian(x),
    "jacobian_dot": lambda m, x: m.jacobian_dot(x, XD),
    "mass_matrix": lambda m, x: m.mass_matrix(x),
    "coriolis_matrix": lambda m, x: m.coriolis_matrix(x, XD),
    "coriolis_vector": lambda m, x: m.coriolis_vector(x, XD),
    "gravity": lambda m, x: m.gravity(x),
    "energy": lambda m, x: m.energy(x, XD),
    "forward_dynamics": lambda m, x: m.forward_dynamics(x, XD, F),
    "inverse_dynamics": lambda m, x: m.inverse_dynamics(x, XD, np.zeros(6)),
    "conditioning": lambda m, x: m.conditioning(x),
    "rk4": lambda m, x: m.rk4(x, XD, F, 5e-4, 3),
}
"""Each model method at a state x near home."""
ON_THE_MACHINE = {
    "max_step": lambda mach, x: mach.max_step,
    "initial_state": lambda mach, x: mach.initial_state(Start(x, XD)),
    "derivative": lambda mach, x: mach.derivative(mach.initial_state(Start(x, XD)), np.ones(6)),
    "simulate": lambda mach, x: mach.simulate(np.ones((5, 6)), 5e-5, start=Start(x=x)),
    "track": lambda mach, x: mach.track(
        np.tile(mach.model.leg_lengths(x), (5, 1)), 5e-5, start=Start(x=x)
    ),
}
"""The same for the machine."""


def _extreme(field, scale):
    """The paper's value of ``field`` times ``scale`` (joints: their coordinates times it)."""
    with np.errstate(over="ignore", under="ignore"):
        return (
            np.asarray(getattr(PAPER, field)) * scale
            if field in SHAPES
            else getattr(PAPER, field) * scale
        )


@pytest.mark.parametrize("field", FIELDS)
@bounded(10)
@given(
    scale=st.sampled_from(EXTREME_SCALES),
    legs=st.sampled_from(sorted(LEG_MODELS)),
    form=st.sampled_from(FORMS),
    electrical=st.sampled_from(["static", "dynamic"]),
    offset=st.one_of(st.just(np.zeros(6)), near_home_poses.map(lambda x: x - HOME)),
)
def test_extreme_params(field, scale, legs, form, electrical, offset):
    """Params with one field at an extreme (but possibly valid) magnitude, and everything built on
    them: Params, Model, each model method at (or near) the home pose, Machine, and what the
    machine computes there."""
    p = assert_finite_or_clear_error(
        lambda: dataclasses.replace(PAPER, **{field: _extreme(field, scale)}), f"Params.{field}"
    )
    if p is None:
        return
    model = assert_finite_or_clear_error(lambda: Model(*form, legs, params=p), "Model")
    assert model is not None, "Model refused Params that Params accepted"
    x = p.home_pose + offset
    for what, call in ON_THE_MODEL.items():
        assert_finite_or_clear_error(lambda: call(model, x), what)
    machine = assert_finite_or_clear_error(lambda: Machine(model, electrical=electrical), "Machine")
    if machine is not None:
        for what, call in ON_THE_MACHINE.items():
            assert_finite_or_clear_error(lambda: call(machine, x), what)


# -- Machine, LegLoop, UserController ------------------------------------------------------


@bounded(50)
@given(
    a=calls(
        model=Arg(models, st.one_of(junk, st.sampled_from([Model, MACHINE, PAPER]))),
        electrical=Arg(
            st.sampled_from(["static", "dynamic"]),
            st.one_of(st.sampled_from(["Static", "", "quasi"]), junk, st.just(["static"])),
        ),
        end_stops=Arg(
            st.sampled_from(["spring", "error"]),
            st.one_of(st.sampled_from(["Spring", "", "none"]), junk, st.just(["spring"])),
        ),
    )
)
def test_machine_construction(a):
    """Machine(model, electrical, end_stops) (model required: None is junk)."""
    assert_finite_or_clear_error(lambda: Machine(**a), "Machine")


GAIN = Arg(
    st.one_of(
        st.floats(0.0, 1e5), st.sampled_from([1, np.float32(1.0), np.int64(3), np.float64(60.0)])
    ),
    st.one_of(
        special_floats,
        junk,
        st.sampled_from([10**400, np.uint64(2**64 - 1), np.longdouble("1e4000")]),
    ),
)


@bounded(50)
@given(a=calls(kp=GAIN, kd=GAIN, voltage_limit=GAIN))
def test_leg_loop_construction(a):
    """LegLoop(kp, kd, voltage_limit) and its gain vector (the voltage limit may be inf:
    none)."""
    loop = assert_finite_or_clear_error(lambda: LegLoop(**a), "LegLoop")
    if loop is not None:
        gains = assert_finite_or_clear_error(lambda: loop.vector()[:2], "LegLoop.vector")
        assert gains is not None and loop.vector()[2] > 0


@numba.njit
def _hold_zero(t, row, l, ld, y, g, voltage):  # never compiled: UserController does not call it
    voltage[:] = 0.0


@bounded(50)
@given(
    a=calls(
        n_gains=Arg(
            st.integers(0, 4), st.one_of(junk, st.sampled_from([-1, 2.0, np.int64(2), True]))
        ),
        gains=array_arg(
            hnp.arrays(np.float64, st.integers(0, 4), elements=st.floats(-10, 10)),
            good_extra=st.none(),
        ),
    )
)
def test_user_controller_gains(a):
    """UserController(function, n_gains, gains): it holds its gains, checked (finite, n_gains
    of them)."""
    controller = assert_finite_or_clear_error(
        lambda: UserController(_hold_zero, a["n_gains"], gains=a["gains"]), "UserController"
    )
    if controller is not None:
        assert controller.gains.shape == (controller.n_gains,)


@st.composite
def machine_states(draw):
    """A valid 30-entry state, from initial_state at a state near home."""
    return MACHINE.initial_state(Start(draw(near_home_poses), draw(rates), draw(currents)))


STATE = Arg(
    st.one_of(machine_states(), presented(machine_states())),
    st.one_of(
        spoiled(machine_states()),
        presented(spoiled(machine_states())),
        junk,
        hnp.arrays(np.float64, (30,), elements=st.floats(allow_nan=False, allow_infinity=False)),
    ),
)


@bounded(50)
@given(
    machine=machines,
    a=calls(
        x=array_arg(poses, good_extra=st.none()),
        xd=array_arg(rates, good_extra=st.none()),
        current=array_arg(currents, good_extra=st.none()),
    ),
)
def test_machine_initial_state(machine, a):
    """initial_state(Start(x, xd, current)), each possibly None (the default)."""
    result = assert_finite_or_clear_error(
        lambda: machine.initial_state(Start(**a)), "initial_state"
    )
    if result is not None:
        assert result.shape == (30,)


@bounded(60)
@given(machine=machines, a=calls(y=STATE, voltage=array_arg(voltages)))
def test_machine_derivative(machine, a):
    """derivative(y (30,), voltage (6,))."""
    assert_finite_or_clear_error(lambda: machine.derivative(**a), "derivative")


@bounded(50)
@given(machine=machines, a=calls(dt=machine_dts))
def test_machine_check_step(machine, a):
    """check_step(dt)."""
    assert_finite_or_clear_error(lambda: machine.check_step(**a), "check_step")


@bounded(50)
@given(machine=machines, a=calls(n_steps=counts, record_every=positive_counts))
def test_machine_record_steps(machine, a):
    """record_steps(n_steps, record_every): the steps a run records."""
    assert_finite_or_clear_error(lambda: machine.record_steps(**a), "record_steps")


GOOD_FUNCTIONS = {
    "zeros": lambda t: np.zeros((len(t), 6)),
    "sine": lambda t: np.sin(np.outer(t, np.arange(1.0, 7.0))),
    "home lengths": lambda t: np.tile(HOME_LENGTHS, (len(t), 1)),
}
BAD_FUNCTIONS = {
    "nan": lambda t: np.full((len(t), 6), NAN),
    "huge": lambda t: np.full((len(t), 6), 1.7e308),
    "five columns": lambda t: np.zeros((len(t), 5)),
    "one row": lambda t: np.zeros((1, 6)),
    "scalar": lambda t: 0.0,
    "strings": lambda t: [["a"] * 6] * len(t),
    "complex": lambda t: np.zeros((len(t), 6), dtype=complex),
    "None": lambda t: None,
    "ragged": lambda t: [[0.0] * 6, [0.0]] * len(t),
}
"""Inputs as functions of the step times t (m,)."""


def _function(name):
    function = {**GOOD_FUNCTIONS, **BAD_FUNCTIONS}[name]
    function.__qualname__ = f"input function {name!r}"  # for hypothesis' report
    return function


def run_inputs(valid_rows):
    """The input argument of a run: (n <= 20, 6) rows or a function of t."""
    return array_arg(
        row_arrays(valid_rows),
        good_extra=st.sampled_from(sorted(GOOD_FUNCTIONS)).map(_function),
        bad_extra=st.sampled_from(sorted(BAD_FUNCTIONS)).map(_function),
    )


RUN = dict(
    dt=machine_dts,
    record_every=run_record_every,
    x0=array_arg(poses, good_extra=st.none()),
    n_steps=Arg(st.none(), positive_counts.bad),
)
OPTIONS = ("record_every", "method", "rtol", "atol")
"""The arguments that go into RunOptions (x0 goes into Start)."""


def _run_arguments(a, data):
    """A run's arguments: a function of t needs n_steps (a good one, unless n_steps is bad).
    Returns the inputs, the keyword arguments other than start and options, and a function
    building (Start, RunOptions), to be called inside the checked call (RunOptions checks its
    fields on construction: a bad one is a clear error there)."""
    a = dict(a)
    inputs = a.pop("inputs")
    if callable(inputs) and a["n_steps"] is None:
        a["n_steps"] = data.draw(st.integers(1, 20), label="n_steps for the function")
    x0 = a.pop("x0")
    options = {name: a.pop(name) for name in OPTIONS if name in a}
    return inputs, a, lambda: dict(start=Start(x=x0), options=RunOptions(**options))


@bounded(50)
@given(
    data=st.data(),
    machine=machines,
    a=calls(
        inputs=run_inputs(voltages),
        **RUN,
        method=Arg(
            st.sampled_from(["RK4", "RK4", "RK4", "RK45", "Radau", "LSODA"]),
            st.one_of(st.sampled_from(["rk4", "", "Euler", "RK4 "]), junk, st.just(["RK4"])),
        ),
        rtol=Arg(
            st.sampled_from([1e-10, 1e-6]),
            st.one_of(st.sampled_from([0.0, -1.0, 1e-300, "1e-6"]), junk),
        ),
        atol=Arg(
            st.sampled_from([1e-12, 1e-8]),
            st.one_of(st.sampled_from([0.0, -1.0, 1e-300, "1e-6"]), junk),
        ),
    ),
)
def test_machine_simulate(data, machine, a):
    """simulate(voltages (n <= 20, 6) or a function of t, dt, n_steps, Start(x0),
    RunOptions(record_every, method, rtol, atol))."""
    inputs, a, how = _run_arguments(a, data)
    assert_finite_or_clear_error(lambda: machine.simulate(inputs, **a, **how()), "simulate")


@bounded(50)
@given(
    data=st.data(),
    machine=machines,
    a=calls(
        inputs=run_inputs(leg_lengths),
        **RUN,
        controller=Arg(
            st.sampled_from(
                [None, "leg-loop", LegLoop(), LegLoop(kp=1.0, kd=2.0, voltage_limit=3.0)]
            ),
            st.one_of(
                st.sampled_from(["open-loop", "", "pid", "leg-loop "]),
                junk,
                st.just(["leg-loop"]),
                st.sampled_from([LegLoop, (40000.0, 0.0, 60.0)]),
            ),
        ),
    ),
)
def test_machine_track(data, machine, a):
    """track(reference lengths (n <= 20, 6) or a function of t, dt, controller (a name or a
    LegLoop), n_steps, Start(x0), RunOptions(record_every))."""
    inputs, a, how = _run_arguments(a, data)
    assert_finite_or_clear_error(lambda: machine.track(inputs, **a, **how()), "track")


class _Captured(Exception):
    """Raised in place of building the compiled loop's settings, so that no loop runs."""


def test_integer_types_reach_the_compiled_loop_as_int64(monkeypatch):
    """numba compiles loop.run once per type signature of its arguments: the settings a run hands
    to it must be typed the same whatever integer type the caller gave record_every (the steps
    recorded are the same), as the old Machine._run did with count().  Checked without running
    (or compiling) anything: loop.RunSettings is replaced by a recorder that stops the run."""
    from stewart_sim.machine import loop

    typed = []

    def capture(*fields):
        typed.append(tuple(numba.typeof(f) for f in fields))
        raise _Captured

    monkeypatch.setattr(loop, "RunSettings", capture)
    for every in (2, np.int64(2), np.uint8(2), np.int32(2), np.uint64(2)):
        with pytest.raises(_Captured):
            MACHINE.simulate(np.zeros((3, 6)), 5e-4, options=RunOptions(record_every=every))
    assert typed[0][2] == numba.int64
    assert all(t == typed[0] for t in typed), typed


# -- metrics -----------------------------------------------------------------------------


def _series_calls(n):
    series = hnp.arrays(np.float64, (n, 6), elements=st.floats(0.25, 0.285))
    return calls(a=array_arg(series), b=array_arg(series))


SERIES_CALLS = {n: _series_calls(n) for n in range(1, 11)}
"""The arguments of cost for n rows, built once (building them per example cost most of the
test)."""


@bounded(60)
@given(data=st.data(), n=st.integers(1, 10))
def test_cost(data, n):
    """analysis.metrics.cost(a, b) of two (n, 6) leg-length series."""
    a = data.draw(SERIES_CALLS[n], label="a, b")
    assert_finite_or_clear_error(lambda: cost(**a), "cost")


# -- inputs that broke the property once: replayed every run --------------------------------


def _state(**entries):
    """A valid machine state at home, with some entries set."""
    y = MACHINE.initial_state(Start(HOME))
    for k, v in entries.items():
        y[int(k[1:])] = v
    return y


def _machine(**fields):
    return Machine(Model(params=dataclasses.replace(PAPER, **fields)), electrical="static")


NEAR_HOME = np.array([0.01, -0.01, 0.26, 0.1, -0.1, 0.2])
KNOWN_INPUTS = {
    # Params and what is built on them
    "Params(platform_mass=10**400)": lambda: dataclasses.replace(PAPER, platform_mass=10**400),
    "Params(platform_inertia=[10**400] * 3)": lambda: dataclasses.replace(
        PAPER, platform_inertia=[10**400] * 3
    ),
    "Machine(gear_ratio=1e200)": lambda: _machine(gear_ratio=1e200),
    "Machine(gear_ratio=5e-324)": lambda: _machine(gear_ratio=5e-324),
    "Machine(screw_lead=1e-300, gear_ratio=1e-300)": lambda: _machine(
        screw_lead=1e-300, gear_ratio=1e-300
    ),
    "Machine(motor_inertia=1.7e308).max_step": lambda: _machine(motor_inertia=1.7e308).max_step,
    "Machine(motor_inductance=1e300, dynamic).max_step": lambda: (
        Machine(
            Model(params=dataclasses.replace(PAPER, motor_inductance=1e300)), electrical="dynamic"
        ).max_step
    ),
    "Machine(lower_leg_mass=1.7e308).derivative": lambda: _machine(
        lower_leg_mass=1.7e308
    ).derivative(_state(), np.ones(6)),
    "Model(home_height=1e-300).conditioning(home)": lambda: Model(
        params=dataclasses.replace(PAPER, home_height=1e-300)
    ).conditioning([0, 0, 1e-300, 0, 0, 0]),
    # Model
    "conditioning(Pz=2.2e-309)": lambda: MODEL.conditioning([0, 0, 2.2e-309, 0, 0, 0]),
    "conditioning(Px=1e150)": lambda: MODEL.conditioning([1e150, 0, 0.25, 0, 0, 0]),
    "rk4(dt=10**400)": lambda: MODEL.rk4(HOME, np.zeros(6), np.zeros(6), 10**400, 2),
    "rk4(n_steps=10**13)": lambda: MODEL.rk4(HOME, np.zeros(6), np.zeros(6), 1e-3, 10**13),
    # Machine
    "Machine(electrical=['static'])": lambda: Machine(MODEL, electrical=["static"]),
    "Machine(electrical={})": lambda: Machine(MODEL, electrical={}),
    "initial_state(xd0=1e308)": lambda: MACHINE.initial_state(Start(HOME, np.full(6, 1e308))),
    "initial_state(a tuple, not a Start)": lambda: MACHINE.initial_state((HOME, np.zeros(6))),
    "derivative(y[6]=1e200)": lambda: MACHINE.derivative(_state(y6=1e200), np.zeros(6)),
    "derivative(voltage=1.7e308)": lambda: MACHINE.derivative(_state(), [1.7e308, 0, 0, 0, 0, 0]),
    "check_step(10**400)": lambda: MACHINE.check_step(10**400),
    "record_steps(5, 0)": lambda: MACHINE.record_steps(5, 0),
    "record_steps(-1, 1)": lambda: MACHINE.record_steps(-1, 1),
    "record_steps(None, 1)": lambda: MACHINE.record_steps(None, 1),
    "record_steps(True, 1)": lambda: MACHINE.record_steps(True, 1),
    "record_steps(10**400, 1)": lambda: MACHINE.record_steps(10**400, 1),
    "record_steps(10**13, 1)": lambda: MACHINE.record_steps(10**13, 1),
    "simulate(dt=10**400)": lambda: MACHINE.simulate(np.zeros((3, 6)), 10**400),
    "simulate(record_every=10**400)": lambda: MACHINE.simulate(
        np.zeros((3, 6)), 5e-4, options=RunOptions(record_every=10**400)
    ),
    "simulate(record_every=2**63)": lambda: MACHINE.simulate(
        np.zeros((3, 6)), 5e-4, options=RunOptions(record_every=2**63)
    ),
    "simulate(options=a dict)": lambda: MACHINE.simulate(
        np.zeros((3, 6)), 5e-4, options={"record_every": 2}
    ),
    "simulate(start=a pose, not a Start)": lambda: MACHINE.simulate(
        np.zeros((3, 6)), 5e-4, start=HOME
    ),
    "simulate(function, n_steps=10**400)": lambda: MACHINE.simulate(
        lambda t: np.zeros((len(t), 6)), 5e-4, n_steps=10**400
    ),
    "track(controller=array)": lambda: MACHINE.track(
        np.tile(HOME_LENGTHS, (3, 1)), 5e-4, controller=np.zeros(6, dtype="datetime64[s]")
    ),
    "LegLoop(kp=10**400)": lambda: LegLoop(kp=10**400),
    # metrics
    "cost(nan)": lambda: cost([[NAN] * 6], [[0.25] * 6]),
    "cost(None rows)": lambda: cost([[None] * 6], [[0.25] * 6]),
    "cost(1e308 - -1e308)": lambda: cost([[1e308] * 6], [[-1e308] * 6]),
    "cost(10**400)": lambda: cost([[10**400] * 6], [[0.25] * 6]),
    "cost(dicts)": lambda: cost([[{}] * 6], [[0.25] * 6]),
    "cost(None, Ellipsis)": lambda: cost(None, Ellipsis),
    "cost(complex)": lambda: cost(np.full((1, 6), 0.25 + 1j), np.full((1, 6), 0.25)),
    # these hold (kept so that they stay so)
    "leg_lengths(near home)": lambda: MODEL.leg_lengths(NEAR_HOME),
    "forward_dynamics(xd=1e200)": lambda: MODEL.forward_dynamics(
        NEAR_HOME, np.full(6, 1e200), np.zeros(6)
    ),
    "energy(angles=1e300)": lambda: MODEL.energy([0, 0, 0.25, 1e300, 1e300, 1e300], np.ones(6)),
    "jacobian(longdouble 1e4000)": lambda: MODEL.jacobian(
        np.array([np.longdouble("1e4000"), 0, 0.25, 0, 0, 0])
    ),
    "simulate(voltage=1.7e308)": lambda: MACHINE.simulate(np.full((3, 6), 1.7e308), 5e-4),
    "rk4(n_steps=2**62)": lambda: MODEL.rk4(HOME, np.zeros(6), np.zeros(6), 1e-3, 2**62),
}


@pytest.mark.parametrize("name", list(KNOWN_INPUTS))
def test_known_inputs(name):
    """Each input here once broke the property (or is a near miss of one that did)."""
    assert_finite_or_clear_error(KNOWN_INPUTS[name], name)


# -- the helper itself ---------------------------------------------------------------------


def test_the_helper_tells_failures_from_clear_errors():
    """The property's own checks: what passes and what fails."""

    def raising(error):
        def call():
            raise error

        return call

    assert assert_finite_or_clear_error(lambda: (np.ones(3), 1.0, {"a": [2]})) is not None
    assert assert_finite_or_clear_error(raising(ValueError("x must be finite"))) is None
    assert assert_finite_or_clear_error(raising(FloatingPointError("overflow"))) is None
    for bad in (
        lambda: np.array([1.0, NAN]),
        lambda: (1.0, INF),
        lambda: np.ones(2, dtype=complex),
        lambda: np.array([0, 1], dtype=object),
        lambda: {"a": -INF},
        lambda: None,
        lambda: "1.0",
        raising(ValueError("")),
        raising(TypeError("t")),
        raising(IndexError("i")),
        raising(ZeroDivisionError("z")),
        raising(OverflowError("o")),
        raising(MemoryError("m")),
        raising(numba.core.errors.NumbaValueError("n")),
    ):
        with pytest.raises(AssertionError):
            assert_finite_or_clear_error(bad)
