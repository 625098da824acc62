"""The encoders as the controllers read them (machine.sensing): resolution, noise and delay.

Read back through a PythonController that keeps what it is handed, against the run's own
records of the true encoder lengths (every step recorded): quantized readings are multiples
of the resolution within half of it of the true length, their rate the difference of two
readings over the sample period; noisy readings have the noise's standard deviation (within
8 % over 3000 readings) and repeat with their seed; a delay of k samples hands the readings of
k samples before; the compiled leg loop reads what the Python one reads; the ideal default
changes nothing."""

import numba
import numpy as np
import pytest

from stewart_sim import (
    ArgumentError,
    LegLoop,
    Machine,
    MinimumJerk,
    Model,
    PythonController,
    RunOptions,
    Sensing,
    Start,
    UserController,
)
from stewart_sim.presets import paper

DT, PERIOD, STEPS = 1e-4, 1e-3, 5000
EVERY = RunOptions(progress=False)


def move(p):
    return MinimumJerk(p.home_pose, p.home_pose + [0.002, -0.001, 0.003, 0, 0.01, 0], 0.4, t0=0)


def leg_loop_in_python(readings):
    """The leg loop's law (kp 40 V/mm) as a PythonController that keeps its readings."""

    def law(t, row, l, ld, x, xd, terms, memory):
        readings.append((t, l.copy(), ld.copy()))
        return 40000.0 * (row[:6] - l)

    return PythonController(law, sample_period=PERIOD)


def run(sensing, readings=None):
    machine = Machine(Model(params=paper.params()), electrical="static", sensing=sensing)
    readings = [] if readings is None else readings
    r = machine.track(
        move(machine.model.params),
        DT,
        leg_loop_in_python(readings),
        n_steps=STEPS,
        start=Start(),
        options=EVERY,
    )
    return r, readings


def test_quantized_readings_and_their_rates():
    """1 um counts: every reading a whole count, within half a count of the true length at its
    step; its rate the difference of two readings over 1 ms (the exact rate first)."""
    r, readings = run(Sensing(resolution=1e-6))
    for n, (t, l, ld) in enumerate(readings):
        step = int(round(t / DT))
        np.testing.assert_allclose(l / 1e-6, np.round(l / 1e-6), rtol=0, atol=1e-6)
        assert np.abs(l - r.leg_lengths_integrated[step]).max() <= 0.5e-6 * (1 + 1e-9)
        if n:
            np.testing.assert_allclose(ld, (l - readings[n - 1][1]) / PERIOD, rtol=1e-9, atol=0)


def test_noise_has_its_deviation_and_its_seed():
    """2 um of noise: the readings' deviation from the true lengths has a standard deviation
    of 2 um (8 %) and a mean within 4 standard errors of 0; the same seed repeats the run to
    the bit, another does not."""
    r, readings = run(Sensing(noise=2e-6, seed=7))
    steps = [int(round(t / DT)) for t, _, _ in readings]
    errors = np.array([l for _, l, _ in readings]) - r.leg_lengths_integrated[steps]
    assert errors.std() == pytest.approx(2e-6, rel=0.08)
    assert abs(errors.mean()) < 4 * 2e-6 / np.sqrt(errors.size)
    again, readings_again = run(Sensing(noise=2e-6, seed=7))
    np.testing.assert_array_equal(again.x, r.x)
    other, _ = run(Sensing(noise=2e-6, seed=8))
    assert np.abs(other.x - r.x).max() > 0


def test_delay_hands_the_readings_of_k_samples_before():
    """A 3-sample delay: the reading at sample n is the true length at sample n - 3 (the first
    one before that), to the bit."""
    r, readings = run(Sensing(delay=3))
    for n, (_, l, _) in enumerate(readings):
        source = int(round(readings[max(n - 3, 0)][0] / DT))
        np.testing.assert_array_equal(l, r.leg_lengths_integrated[source])


def test_the_compiled_loop_reads_the_same():
    """A compiled UserController with the leg loop's law, sampled at 1 ms, with quantized,
    noisy, delayed readings runs the same as the Python law reading them (1e-12 m): both read
    through one sensor model."""
    sensing = Sensing(resolution=5e-7, noise=1e-6, delay=2, seed=3)
    python, _ = run(sensing)
    machine = Machine(Model(params=paper.params()), electrical="static", sensing=sensing)

    @numba.njit
    def law(t, row, l, ld, x, xd, terms, gains, memory, voltage):
        for i in range(6):
            voltage[i] = gains[0] * (row[i] - l[i])

    compiled = machine.track(
        move(machine.model.params),
        DT,
        UserController(law, n_gains=1, gains=[40000.0], sample_period=PERIOD),
        n_steps=STEPS,
        options=EVERY,
    )
    np.testing.assert_allclose(compiled.x, python.x, rtol=0, atol=1e-12)


def test_ideal_sensing_changes_nothing():
    machine = Machine(Model(params=paper.params()), electrical="static")
    ideal = Machine(Model(params=paper.params()), electrical="static", sensing=Sensing())
    a = machine.track(move(machine.model.params), DT, LegLoop(), n_steps=2000, options=EVERY)
    b = ideal.track(move(machine.model.params), DT, LegLoop(), n_steps=2000, options=EVERY)
    np.testing.assert_array_equal(a.x, b.x)


@pytest.mark.parametrize(
    "fields, name",
    [
        (dict(resolution=-1e-6), "Sensing.resolution"),
        (dict(noise=np.nan), "Sensing.noise"),
        (dict(delay=17), "Sensing.delay"),
        (dict(delay=1.5), "Sensing.delay"),
        (dict(seed=2**48), "Sensing.seed"),
    ],
)
def test_bad_sensing_is_refused(fields, name):
    with pytest.raises(ArgumentError) as err:
        Sensing(**fields)
    assert err.value.argument == name


def test_the_builtin_leg_loop_reads_the_same():
    """The compiled LegLoop (every step) with 1 um counts and a 1-step delay runs the same as
    its law in Python sampled every step through the same sensor (1e-12 m)."""
    sensing = Sensing(resolution=1e-6, delay=1)
    machine = Machine(Model(params=paper.params()), electrical="static", sensing=sensing)
    trajectory = move(machine.model.params)
    builtin = machine.track(trajectory, DT, LegLoop(), n_steps=1000, options=EVERY)

    def law(t, row, l, ld, x, xd, terms, memory):
        return np.clip(40000.0 * (row[:6] - l), -60.0, 60.0)

    python = machine.track(
        trajectory, DT, PythonController(law, sample_period=DT), n_steps=1000, options=EVERY
    )
    np.testing.assert_allclose(builtin.x, python.x, rtol=0, atol=1e-12)
