"""Property-based tests of every public entry point: a finite answer or a clear error.

The property, for every public function and constructor of ``stewart_sim`` that takes numbers
(``Model`` and its methods, ``Machine`` and its methods, ``Params``, ``LegLoop``,
``UserController.check_gains``, ``metrics.cost``), whatever it is given:

* it returns a finite answer: every number in what it returns (recursing into tuples, lists,
  dicts and ``SimulationResult``) is a real number and finite -- never NaN, never inf, never a
  complex or object array; or
* it raises a *clear error*: a ``ValueError`` (a bad argument) or a ``FloatingPointError``
  (a computation that left the finite numbers: ``machine.SimulationError`` is one), with a
  non-empty message.

Anything else is a failure: a NaN or inf returned (it would flow silently into results and
plots), a ``TypeError``, ``IndexError``, ``ZeroDivisionError``, ``OverflowError``,
``MemoryError`` or ``SystemError`` out of numpy or Python (the caller cannot tell a bad
argument from a bug, and the message does not name the argument), or any numba error (also
the ones that subclass ValueError or TypeError: an argument reached compiled code without
being checked).

Why: the package promises "nothing silent" (checks.finite_result: no public function returns
NaN or inf) and names the argument it refuses.  Example-based tests check the inputs someone
thought of; these throw random shapes ((5,), (7,), (6, 1), (2, 6), empty ...), dtypes (bool,
complex, strings, None, objects, datetimes, Python ints too large for a float), non-finite
values and extreme magnitudes (1e200, 1e-300, 5e-324, 1.7e308) at every argument, next to
valid values (poses within +-30 mm and +-20 deg of home, rates of a few m/s or rad/s) so that
one bad argument among good ones reaches the deep code paths.

Runs are reproducible (derandomize=True, no example database) and bounded (max_examples per
test, a few compiled steps per simulation).  A failure is a bug in the library, not in this
file: the test stays strict.
"""
import dataclasses
import math
import operator

import numba
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from stewart_sim import Machine, Model, Params
from stewart_sim.controllers import LegLoop, UserController
from stewart_sim.generated_code import FORMS
from stewart_sim.legs import LEG_MODELS
from stewart_sim.machine import SimulationResult
from stewart_sim.metrics import cost

# -- the property ------------------------------------------------------------------------

CLEAR_ERRORS = (ValueError, FloatingPointError)
"""What a refusal may raise (SimulationError is a FloatingPointError, LinAlgError a ValueError)."""
RETURNED_OBJECTS = (Model, Machine, Params, LegLoop, UserController)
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
    elif isinstance(value, RETURNED_OBJECTS):
        pass
    elif isinstance(value, np.ndarray):
        assert value.dtype.kind in "fiu", f"{path} is a {value.dtype} array, not real numbers"
        assert np.isfinite(value).all(), f"{path} is not finite: {value!r}"
    elif isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        pass
    elif isinstance(value, (float, np.floating)):
        assert math.isfinite(value), f"{path} is not finite: {value!r}"
    else:
        raise AssertionError(f"{path} is of unexpected type {type(value).__name__}: {value!r}")


def assert_finite_or_clear_error(call):
    """Run ``call()``: return its result if every number in it is finite, None if it raised a
    clear error (ValueError or FloatingPointError with a message, not from numba); anything
    else is an AssertionError, chained to the original exception (so that hypothesis reports
    each kind of failure separately)."""
    try:
        result = call()
    except CLEAR_ERRORS as error:
        if type(error).__module__.startswith("numba"):
            raise AssertionError(f"numba error {type(error).__qualname__} escaped: {error}") from error
        if not str(error).strip():
            raise AssertionError(f"{type(error).__name__} with an empty message") from error
        return None
    except Exception as error:   # noqa: BLE001 (the point: any other exception is a failure)
        raise AssertionError(f"unexpected {type(error).__module__}.{type(error).__qualname__}: "
                             f"{str(error)[:300]}") from error
    _check_finite(result, "the result")
    return result


# -- the objects under test, built once ----------------------------------------------------

PAPER = Params.paper()
MODELS = {(j, w, legs): Model(j, w, legs, params=PAPER) for j, w in FORMS for legs in LEG_MODELS}
MACHINES = {
    "static A exact lumped": Machine(MODELS["A", "exact", "lumped"], electrical="static"),
    "static B paper two_mass": Machine(MODELS["B", "paper", "two_mass"], electrical="static"),
    "dynamic A paper massless": Machine(MODELS["A", "paper", "massless"], electrical="dynamic"),
}
HOME = PAPER.home_pose
HOME_LENGTHS = MODELS["A", "exact", "lumped"].leg_lengths(HOME)

SETTINGS = settings(deadline=None, derandomize=True, database=None, print_blob=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.large_base_example, HealthCheck.filter_too_much])


def bounded(n):
    return settings(SETTINGS, max_examples=n)


models = st.sampled_from(sorted(MODELS)).map(MODELS.__getitem__)
machines = st.sampled_from(sorted(MACHINES)).map(MACHINES.__getitem__)

# -- strategies --------------------------------------------------------------------------

NAN, INF = math.nan, math.inf
SPECIAL_FLOATS = (0.0, -0.0, 5e-324, 1e-300, -1e-300, 1e200, -1e200, 1.7e308, -1.7e308, NAN, INF, -INF)
special_floats = st.sampled_from(SPECIAL_FLOATS)
ANGLE = math.radians(20.0)


def vectors(*entries):
    """A float array, one entry per strategy."""
    return st.tuples(*entries).map(lambda t: np.array(t, dtype=float))


near_home_poses = vectors(*[st.floats(-0.03, 0.03)] * 2, st.floats(0.22, 0.28), *[st.floats(-ANGLE, ANGLE)] * 3)
wide_poses = vectors(*[st.floats(-1.0, 1.0)] * 2, st.floats(-0.5, 1.5), *[st.floats(-7.0, 7.0)] * 3)
"""Anywhere: out of reach, below the base, at the gimbal lock, near singularities."""
poses = st.one_of(near_home_poses, near_home_poses, wide_poses)
rates = vectors(*[st.floats(-3.0, 3.0)] * 6)
forces = vectors(*[st.floats(-3000.0, 3000.0)] * 6)
accelerations = vectors(*[st.floats(-100.0, 100.0)] * 6)
voltages = vectors(*[st.floats(-60.0, 60.0)] * 6)
currents = vectors(*[st.floats(-10.0, 10.0)] * 6)
leg_lengths = vectors(*[st.floats(0.25, 0.285)] * 6)


@st.composite
def spoiled(draw, valid):
    """A valid array with some entries replaced by extreme or non-finite values."""
    arr = np.array(draw(valid), dtype=float)
    if arr.size == 0:
        return arr
    for k in draw(st.lists(st.integers(0, arr.size - 1), min_size=1, max_size=arr.size, unique=True)):
        arr.flat[k] = draw(special_floats)
    return arr


def _present(arr, how):
    """The same numbers in another container or layout."""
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
        wide = np.zeros(arr.shape[:-1] + (2 * arr.shape[-1],)) if arr.ndim else np.zeros(2)
        wide[..., ::2] = arr
        return wide[..., ::2]
    if how == "fortran":
        return np.asfortranarray(arr)
    return arr


def presented(arrays):
    return st.tuples(arrays, st.sampled_from(
        ["array", "list", "tuple", "float32", "int64", "longdouble", "strided", "fortran"])).map(
        lambda t: _present(*t))


WRONG_SHAPES = [(), (0,), (1,), (5,), (7,), (6, 1), (1, 6), (2, 6), (3, 2), (6, 6), (0, 6), (2, 3, 6), (30,)]
any_floats = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True)
junk = st.one_of(
    st.none(), st.booleans(), st.just(np.True_), st.just(Ellipsis), st.just(object()), st.just({}),
    st.just({"x": 1.0}), st.just({1.0, 2.0}), st.just(slice(None)), st.just(b"\x00" * 6),
    st.sampled_from(["", "abc", "0.25", "nan", "1e200"]),
    st.integers(-10**6, 10**6), any_floats, st.complex_numbers(), st.just(10**400), st.just(-10**400),
    st.just([10**400] * 6), st.just([0.0, [0.0], 0.25, 0.0, 0.0, 0.0]), st.just([[0.0] * 6, [0.0] * 5]),
    st.lists(st.sampled_from(["a", "1.0", ""]), min_size=6, max_size=6),
    st.lists(st.sampled_from([0.25, None, "a", 1, [1.0]]), min_size=6, max_size=6).map(
        lambda v: np.array(v, dtype=object)),
    hnp.arrays(np.bool_, st.sampled_from([(6,), (2, 6), (30,)])),
    hnp.arrays(np.complex128, st.sampled_from([(6,), (2, 6), (30,)]), elements=st.complex_numbers(max_magnitude=1)),
    hnp.arrays(np.dtype("U3"), st.sampled_from([(6,), (2, 6)])),
    st.just(np.zeros(6, dtype="datetime64[s]")), st.just(np.zeros(6, dtype="timedelta64[s]")),
    st.just(np.zeros(6, dtype=[("a", float)])),
    hnp.arrays(np.float64, st.sampled_from(WRONG_SHAPES), elements=any_floats),
)
"""Never a valid argument where an array of numbers is expected."""


def argument(valid):
    """Valid values half of the time (in any container), else spoiled values or junk."""
    return st.one_of(valid, valid, presented(valid), presented(spoiled(valid)), spoiled(valid), junk)


def row_arrays(row, min_rows=1, max_rows=20):
    return st.lists(row, min_size=min_rows, max_size=max_rows).map(lambda rs: np.array(rs).reshape(-1, 6))


dts = st.one_of(
    st.floats(1e-5, 1e-3), st.floats(1e-5, 1e-3), st.floats(1e-5, 1e-3),
    st.sampled_from([0, 0.0, -5e-4, NAN, INF, -INF, 5e-324, 1e-300, 1.0, 1e200, 1.7e308, 10**400, True, False, None,
                     "5e-4", 1 + 0j, [5e-4], np.float32(5e-4), np.float16(5e-4), np.int64(1), np.array(5e-4),
                     np.bool_(True), np.longdouble(5e-4)]))
counts = st.one_of(
    st.integers(0, 20), st.integers(0, 20),
    st.sampled_from([-1, -10**400, 1.5, 3.0, True, False, None, "3", [3], np.int64(3), np.uint8(2), np.float64(3.0),
                     np.array(3), 10**13, 2**62, 2**63, 10**400]))
"""Step and record counts; 10**13 and beyond cannot be allocated (never a real run)."""


# -- Model -------------------------------------------------------------------------------

names = st.one_of(st.sampled_from(["A", "B", "exact", "paper", "massless", "lumped", "two_mass"]),
                  st.sampled_from(["", "a", " A", "A ", "LUMPED", "Exact"]), junk)


@bounded(150)
@given(jacobian=names, angular_velocity=names, legs=names,
       params=st.one_of(st.none(), st.just(PAPER), junk, st.just(Params), st.just(dataclasses.asdict(PAPER))))
def test_model_construction(jacobian, angular_velocity, legs, params):
    """Model(jacobian, angular_velocity, legs, params) with any names and params."""
    assert_finite_or_clear_error(lambda: Model(jacobian, angular_velocity, legs, params=params))


@pytest.mark.parametrize("method", ["leg_lengths", "jacobian", "mass_matrix", "gravity", "conditioning"])
@bounded(120)
@given(model=models, x=argument(poses))
def test_model_pose_methods(method, model, x):
    """Methods of one pose x (6,)."""
    assert_finite_or_clear_error(lambda: getattr(model, method)(x))


@bounded(120)
@given(model=models, xs=st.one_of(argument(row_arrays(poses, 0, 5)), argument(poses)))
def test_leg_lengths_of_rows(model, xs):
    """leg_lengths of an (n, 6) array of poses (or one pose)."""
    result = assert_finite_or_clear_error(lambda: model.leg_lengths(xs))
    if result is not None:
        assert result.shape == np.shape(xs)


@pytest.mark.parametrize("method", ["jacobian_dot", "coriolis_matrix", "coriolis_vector", "energy"])
@bounded(120)
@given(model=models, x=argument(poses), xd=argument(rates))
def test_model_state_methods(method, model, x, xd):
    """Methods of a state (x, xd)."""
    assert_finite_or_clear_error(lambda: getattr(model, method)(x, xd))


@pytest.mark.parametrize("method, third", [("forward_dynamics", forces), ("inverse_dynamics", accelerations)])
@bounded(150)
@given(data=st.data(), model=models, x=argument(poses), xd=argument(rates))
def test_model_dynamics(method, third, data, model, x, xd):
    """forward_dynamics(x, xd, forces) and inverse_dynamics(x, xd, xdd)."""
    z = data.draw(argument(third), label="forces" if method == "forward_dynamics" else "xdd")
    assert_finite_or_clear_error(lambda: getattr(model, method)(x, xd, z))


@bounded(150)
@given(model=models, x0=argument(poses), xd0=argument(rates), f=argument(forces), dt=dts, n_steps=counts)
def test_model_rk4(model, x0, xd0, f, dt, n_steps):
    """rk4(x0, xd0, forces, dt, n_steps), at most 20 steps."""
    result = assert_finite_or_clear_error(lambda: model.rk4(x0, xd0, f, dt, n_steps))
    if result is not None:
        assert result[0].shape == result[1].shape == (n_steps + 1, 6)


# -- Params ------------------------------------------------------------------------------

FIELDS = [f.name for f in dataclasses.fields(Params)]
SHAPES = {"base_joints": (6, 3), "platform_joints": (6, 3), "platform_inertia": (3,)}
values = st.one_of(
    special_floats, any_floats, st.integers(-10**6, 10**6), st.just(10**400), st.just(-10**400),
    st.booleans(), st.just(np.False_), st.none(), st.sampled_from(["", "1.0", "abc"]), st.just(b"1.0"),
    st.complex_numbers(), st.just(1 + 0j), st.just(object()), st.just({}),
    hnp.arrays(np.float64, st.sampled_from([(), (1,), (3,), (6, 3), (3, 6), (6, 3, 1), (0,), (0, 3)]),
               elements=any_floats),
    hnp.arrays(np.float64, st.sampled_from([(3,), (6, 3)]), elements=st.floats(-1.0, 1.0)),
    hnp.arrays(np.bool_, st.sampled_from([(3,), (6, 3)])),
    hnp.arrays(np.complex128, st.sampled_from([(3,), (6, 3)]), elements=st.complex_numbers(max_magnitude=1)),
    st.just([1.0, 2.0, [3.0]]), st.just([10**400] * 3), st.just(["1", "2", "3"]),
    st.just(np.array([1.0, None, 2.0], dtype=object)),
)


@bounded(200)
@given(field=st.sampled_from(FIELDS), value=values)
def test_params_replace(field, value):
    """dataclasses.replace(Params.paper(), field=value) with any value."""
    assert_finite_or_clear_error(lambda: dataclasses.replace(PAPER, **{field: value}))


EXTREME_SCALES = [0.0, 5e-324, 1e-300, 1e-150, 1e-30, 1e30, 1e150, 1e200, 1e300, 1.7e308]


def _extreme(field, scale):
    """The paper's value of ``field`` times ``scale`` (joints: their coordinates times it)."""
    return np.asarray(getattr(PAPER, field)) * scale if field in SHAPES else getattr(PAPER, field) * scale


@bounded(150)
@given(field=st.sampled_from(FIELDS), scale=st.sampled_from(EXTREME_SCALES), legs=st.sampled_from(sorted(LEG_MODELS)),
       form=st.sampled_from(FORMS), electrical=st.sampled_from(["static", "dynamic"]))
def test_extreme_params_through_the_model_and_machine(field, scale, legs, form, electrical):
    """Params with one field at an extreme (but possibly valid) magnitude, then everything built
    on them: Model, its methods at home, Machine, its state, derivative and a 5-step run."""
    p = assert_finite_or_clear_error(lambda: dataclasses.replace(PAPER, **{field: _extreme(field, scale)}))
    if p is None:
        return
    model = assert_finite_or_clear_error(lambda: Model(*form, legs, params=p))
    assert model is not None, "Model refused valid Params"
    x, xd, f = p.home_pose, np.full(6, 0.1), np.full(6, 10.0)
    for call in (lambda: model.leg_lengths(x), lambda: model.jacobian(x), lambda: model.jacobian_dot(x, xd),
                 lambda: model.mass_matrix(x), lambda: model.coriolis_matrix(x, xd),
                 lambda: model.coriolis_vector(x, xd), lambda: model.gravity(x), lambda: model.energy(x, xd),
                 lambda: model.forward_dynamics(x, xd, f), lambda: model.inverse_dynamics(x, xd, np.zeros(6)),
                 lambda: model.conditioning(x), lambda: model.rk4(x, xd, f, 5e-4, 3)):
        assert_finite_or_clear_error(call)
    machine = assert_finite_or_clear_error(lambda: Machine(model, electrical=electrical))
    if machine is None:
        return
    dt = assert_finite_or_clear_error(lambda: min(5e-5, 0.5 * machine.max_step))
    y = assert_finite_or_clear_error(lambda: machine.initial_state(x, xd))
    if y is not None:
        assert_finite_or_clear_error(lambda: machine.derivative(y, np.full(6, 1.0)))
    if dt is not None:
        assert_finite_or_clear_error(lambda: machine.simulate(np.full((5, 6), 1.0), dt))


# -- Machine -----------------------------------------------------------------------------

electricals = st.one_of(st.sampled_from(["static", "dynamic", "Static", "", "quasi"]), junk)
end_stops = st.one_of(st.sampled_from(["spring", "error", "Spring", ""]), junk)


@bounded(150)
@given(model=st.one_of(st.none(), models, junk, st.just(Model), st.just(MACHINES["static A exact lumped"])),
       electrical=electricals, leg_loop=st.one_of(st.none(), st.just(LegLoop()), junk), stops=end_stops)
def test_machine_construction(model, electrical, leg_loop, stops):
    """Machine(model, electrical, leg_loop, end_stops) with anything."""
    assert_finite_or_clear_error(lambda: Machine(model, electrical=electrical, leg_loop=leg_loop, end_stops=stops))


gains = st.one_of(st.floats(0.0, 1e5), special_floats, junk, st.just(10**400), st.just(np.float32(1.0)),
                  st.just(np.int64(3)), st.just(np.uint64(2**64 - 1)))


@bounded(150)
@given(kp=gains, kd=gains, voltage_limit=gains)
def test_leg_loop_construction(kp, kd, voltage_limit):
    """LegLoop(kp, kd, voltage_limit) and its gain vector."""
    loop = assert_finite_or_clear_error(lambda: LegLoop(kp, kd, voltage_limit))
    if loop is not None:
        assert_finite_or_clear_error(loop.vector)


@numba.njit
def _hold_zero(t, row, l, ld, y, g, voltage):   # never compiled: check_gains does not call it
    voltage[:] = 0.0


@bounded(100)
@given(n_gains=st.one_of(st.integers(0, 4), junk), given_gains=st.one_of(argument(vectors(*[st.floats(-1, 1)] * 3)),
                                                                        st.none()))
def test_user_controller_gains(n_gains, given_gains):
    """UserController(function, n_gains) and check_gains(gains)."""
    controller = assert_finite_or_clear_error(lambda: UserController(_hold_zero, n_gains))
    if controller is not None:
        assert_finite_or_clear_error(lambda: controller.check_gains(given_gains))


@st.composite
def machine_states(draw):
    """A valid 30-entry state, from initial_state at a state near home."""
    machine = MACHINES["static A exact lumped"]
    return machine.initial_state(draw(near_home_poses), draw(rates), draw(currents))


states = st.one_of(machine_states(), machine_states(), presented(machine_states()), spoiled(machine_states()),
                   hnp.arrays(np.float64, (30,), elements=st.floats(allow_nan=False, allow_infinity=False)),
                   hnp.arrays(np.float64, st.sampled_from([(29,), (31,), (6,), (30, 1), (1, 30)])), junk)


@bounded(150)
@given(machine=machines, x0=st.one_of(st.none(), argument(poses)), xd0=st.one_of(st.none(), argument(rates)),
       current0=st.one_of(st.none(), argument(currents)))
def test_machine_initial_state(machine, x0, xd0, current0):
    """initial_state(x0, xd0, current0), each argument possibly None (the default)."""
    result = assert_finite_or_clear_error(lambda: machine.initial_state(x0, xd0, current0))
    if result is not None:
        assert result.shape == (30,)


@bounded(150)
@given(machine=machines, y=states, voltage=argument(voltages))
def test_machine_derivative(machine, y, voltage):
    """derivative(y (30,), voltage (6,))."""
    assert_finite_or_clear_error(lambda: machine.derivative(y, voltage))


@bounded(100)
@given(machine=machines, dt=dts, n_steps=counts, record_every=counts)
def test_machine_step_checks(machine, dt, n_steps, record_every):
    """check_step(dt) and record_steps(n_steps, record_every) (counts at most 20, or junk)."""
    assert_finite_or_clear_error(lambda: machine.check_step(dt))
    assert_finite_or_clear_error(lambda: machine.record_steps(n_steps, record_every))


def _input_function(kind):
    """Input functions of the step times t (m,), well- or badly-behaved."""
    return {
        "zeros": lambda t: np.zeros((len(t), 6)),
        "home lengths": lambda t: np.tile(HOME_LENGTHS, (len(t), 1)),
        "nan": lambda t: np.full((len(t), 6), NAN),
        "huge": lambda t: np.full((len(t), 6), 1e200),
        "five columns": lambda t: np.zeros((len(t), 5)),
        "one row": lambda t: np.zeros((1, 6)),
        "scalar": lambda t: 0.0,
        "strings": lambda t: [["a"] * 6] * len(t),
        "complex": lambda t: np.zeros((len(t), 6), dtype=complex),
        "None": lambda t: None,
    }[kind]


input_functions = st.sampled_from(["zeros", "home lengths", "nan", "huge", "five columns", "one row", "scalar",
                                   "strings", "complex", "None"]).map(_input_function)
methods = st.one_of(st.just("RK4"), st.just("RK4"), st.just("RK4"),
                    st.sampled_from(["RK45", "Radau", "LSODA", "rk4", "", "Euler"]), junk)
tolerances = st.one_of(st.just(1e-10), st.sampled_from([1e-3, 0.0, -1.0, 1e-300, NAN, INF, "1e-6", None, [1e-6] * 30]))


def _run_inputs(valid_rows, data, machine):
    inputs = data.draw(st.one_of(argument(row_arrays(valid_rows, 1, 20)), input_functions), label="inputs")
    n_steps = data.draw(st.one_of(st.none(), counts) if not callable(inputs) else counts, label="n_steps")
    return inputs, n_steps


@bounded(120)
@given(data=st.data(), machine=machines, dt=dts, record_every=counts,
       x0=st.one_of(st.none(), st.none(), argument(poses)), method=methods, rtol=tolerances, atol=tolerances)
def test_machine_simulate(data, machine, dt, record_every, x0, method, rtol, atol):
    """simulate(voltages (n <= 20, 6) or a function of t, dt, x0, record_every, method, rtol, atol, n_steps)."""
    inputs, n_steps = _run_inputs(voltages, data, machine)
    assert_finite_or_clear_error(lambda: machine.simulate(inputs, dt, x0=x0, record_every=record_every,
                                                          method=method, rtol=rtol, atol=atol, n_steps=n_steps))


controllers = st.one_of(st.none(), st.none(), st.just("leg-loop"), st.sampled_from(["open-loop", "", "pid"]), junk)


@bounded(120)
@given(data=st.data(), machine=machines, dt=dts, record_every=counts,
       x0=st.one_of(st.none(), st.none(), argument(poses)), controller=controllers,
       gains_=st.one_of(st.none(), junk))
def test_machine_track(data, machine, dt, record_every, x0, controller, gains_):
    """track(reference lengths (n <= 20, 6) or a function of t, dt, controller, x0, record_every, n_steps)."""
    inputs, n_steps = _run_inputs(leg_lengths, data, machine)
    assert_finite_or_clear_error(lambda: machine.track(inputs, dt, controller=controller, record_every=record_every,
                                                       x0=x0, gains=gains_, n_steps=n_steps))


# -- metrics -----------------------------------------------------------------------------

@st.composite
def cost_pairs(draw):
    """Two leg-length series: of one shape (valid or spoiled), or anything."""
    a = draw(argument(row_arrays(leg_lengths, 1, 10)))
    shape = np.shape(a) if isinstance(a, np.ndarray) and a.dtype.kind in "fiu" else None
    if shape is not None and draw(st.booleans()):
        b = draw(st.one_of(hnp.arrays(np.float64, shape, elements=st.floats(0.25, 0.285)),
                           spoiled(hnp.arrays(np.float64, shape, elements=st.floats(0.25, 0.285)))))
    else:
        b = draw(argument(row_arrays(leg_lengths, 1, 10)))
    return a, b


@bounded(150)
@given(pair=cost_pairs(), swap=st.booleans())
def test_cost(pair, swap):
    """metrics.cost(a, b) of two (n, 6) leg-length series."""
    a, b = pair[::-1] if swap else pair
    assert_finite_or_clear_error(lambda: cost(a, b))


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
    for bad in (lambda: np.array([1.0, NAN]), lambda: (1.0, INF), lambda: np.ones(2, dtype=complex),
                lambda: {"a": -INF}, lambda: None, lambda: "1.0", raising(ValueError("")),
                raising(TypeError("t")), raising(IndexError("i")), raising(ZeroDivisionError("z")),
                raising(OverflowError("o")), raising(numba.core.errors.NumbaValueError("n")),
                lambda: operator.truediv(1, 0)):
        with pytest.raises(AssertionError):
            assert_finite_or_clear_error(bad)
