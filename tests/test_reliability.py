"""Nothing silent: each failure a hostile user found, reproduced, gives a finite right answer or
a clear error (a ValueError or FloatingPointError naming the culprit; exit 2 or 1 with one line
on the command line).  Static electrical model and 0.5 ms steps unless a case needs otherwise."""
import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from stewart_sim import Machine, Model, Params, cli
from stewart_sim.controllers import LegLoop
from stewart_sim.machine import SimulationError
from stewart_sim.metrics import cost
from stewart_sim.readers import read_measured_csv

P = Params.paper()
HOME = P.home_pose
DT = 5e-4


@pytest.fixture(scope="module")
def model():
    return Model("A", "exact", "lumped", P)


@pytest.fixture(scope="module")
def machine(model):
    return Machine(model, electrical="static")


def zero_length_leg_pose():
    """The platform placed so that leg 1's top joint is on its base joint."""
    x = np.r_[P.base_joints[0] - P.platform_joints[0], 0.0, 0.0, 0.0]
    x[2] += 1e-300
    return x


# -- 1. memory safety ------------------------------------------------------------------------
def test_short_state_is_refused(machine):
    """Machine.derivative(state[:24]) returned 1.9e219 from neighbouring memory."""
    y = machine.initial_state()
    with pytest.raises(ValueError, match=r"y must have shape \(30,\)"):
        machine.derivative(y[:24], np.zeros(6))
    with pytest.raises(ValueError, match="voltage"):
        machine.derivative(y, np.zeros(5))


# -- 1. NaN or inf returned ------------------------------------------------------------------
@pytest.mark.parametrize("call", ["jacobian", "mass_matrix", "gravity", "energy", "inverse_dynamics",
                                  "leg_lengths", "initial_state"])
def test_zero_length_leg_is_refused(model, machine, call):
    x = zero_length_leg_pose()
    calls = {"jacobian": lambda: model.jacobian(x), "mass_matrix": lambda: model.mass_matrix(x),
             "gravity": lambda: model.gravity(x), "energy": lambda: model.energy(x, np.zeros(6)),
             "inverse_dynamics": lambda: model.inverse_dynamics(x, np.zeros(6), np.zeros(6)),
             "leg_lengths": lambda: model.leg_lengths(x), "initial_state": lambda: machine.initial_state(x)}
    with pytest.raises(ValueError, match="out of reach"):
        calls[call]()


@pytest.mark.parametrize("call", ["forward_dynamics", "coriolis_vector"])
def test_huge_rates_are_an_error_not_nan(model, call):
    """Rates of 1e200 gave NaN: terms quadratic in the rates overflow, which is an error."""
    xd = np.full(6, 1e200)
    with pytest.raises(FloatingPointError, match="not finite"):
        {"forward_dynamics": lambda: model.forward_dynamics(HOME, xd, np.zeros(6)),
         "coriolis_vector": lambda: model.coriolis_vector(HOME, xd)}[call]()


def test_huge_rates_in_linear_terms_are_finite(model):
    """V_m and Jdot are linear in the rates: at 1e200 they are finite, and 1e200 times their
    value at unit rates (1e-12 relative)."""
    xd = np.linspace(-1.0, 1.0, 6)
    for f in (model.coriolis_matrix, model.jacobian_dot):
        np.testing.assert_allclose(f(HOME, 1e200 * xd), 1e200 * f(HOME, xd), rtol=1e-12)


def test_pose_far_away_is_refused(model):
    """Poses at 1e200 m gave inf leg lengths and a zero Jacobian."""
    x = np.array([0.0, 0.0, 1e200, 0.0, 0.0, 0.0])
    for call in (model.leg_lengths, model.jacobian, model.mass_matrix):
        with pytest.raises(ValueError, match="out of reach"):
            call(x)


def test_cost_of_nothing_is_an_error():
    with pytest.raises(ValueError):
        cost(np.zeros((0, 6)), np.zeros((0, 6)))


# -- 1. singular and out-of-workspace configurations -----------------------------------------
def test_near_singular_pose_refused_by_analysis(model):
    """At gamma = pi/2 (cond J = 5e17) inverse_dynamics returned 1e17 N."""
    x = HOME.copy()
    x[5] = np.pi / 2
    assert model.conditioning(x) > 1e12
    with pytest.raises(ValueError, match="singularity"):
        model.inverse_dynamics(x, np.zeros(6), np.zeros(6))


def test_conditioning_does_not_depend_on_units(model):
    """The same platform in millimetres (every length x 1000, masses kept) has the same scaled
    condition number, to 1e-9; the paper's platform is 3.85 at home."""
    k = 1000.0
    mm = dataclasses.replace(P, base_joints=k * P.base_joints, platform_joints=k * P.platform_joints,
                             home_height=k * P.home_height, lower_leg_length=k * P.lower_leg_length,
                             upper_leg_length=k * P.upper_leg_length, stroke=k * P.stroke,
                             leg_travel=k * P.leg_travel)
    x = HOME + np.r_[0.01, -0.005, 0.01, 0.1, -0.05, 0.2]
    x_mm = np.r_[k * x[:3], x[3:]]
    assert Model("A", "exact", "lumped", mm).conditioning(x_mm) == pytest.approx(model.conditioning(x), rel=1e-9)
    assert model.conditioning(HOME) == pytest.approx(3.849, abs=1e-3)


@pytest.mark.parametrize("field", ["base_joints", "platform_joints"])
def test_collinear_joints_are_refused(field):
    line = np.column_stack([np.linspace(-0.1, 0.1, 6), np.zeros(6), np.zeros(6)])
    with pytest.raises(ValueError, match="one line"):
        dataclasses.replace(P, **{field: line})


def test_platform_below_the_base_is_refused(model):
    x = HOME.copy()
    x[2] = -0.25
    with pytest.raises(ValueError, match="above the base"):
        model.jacobian(x)


def test_simulation_stops_at_a_singularity(machine):
    """A simulation that reaches a singular pose stops with the time and the pose."""
    m = Machine(Model("A", "exact", "massless", dataclasses.replace(P, leg_travel=0.2)), electrical="static")
    x0 = HOME.copy()
    x0[5] = np.radians(89.99)
    assert m.model.conditioning(x0) > 1e3
    with pytest.raises(SimulationError, match=r"t = 0 s\): the pose reached a singularity.*x = \[") as info:
        m.simulate(np.zeros((400, 6)), DT, x0=x0)
    assert len(info.value.result.t) == 1


# -- 1. gimbal lock during integration -------------------------------------------------------
def test_rk4_stops_at_the_gimbal_lock(model):
    """From beta = pi/2 - 0.05 with betadot = 2 rad/s the integration used to cross the lock with
    rates of 8000 rad/s and 3 % energy drift: it stops, naming the time and the pose."""
    x0 = HOME.copy()
    x0[4] = np.pi / 2 - 0.05
    xd0 = np.zeros(6)
    xd0[4] = 2.0
    F = model.inverse_dynamics(HOME, np.zeros(6), np.zeros(6))
    with pytest.raises(FloatingPointError, match="gimbal") as info:
        model.rk4(x0, xd0, F, 1e-4, 1000)
    assert "t = 0.0" in str(info.value)


def test_machine_stops_at_the_gimbal_lock():
    m = Machine(Model("A", "exact", "massless", dataclasses.replace(P, leg_travel=0.2)), electrical="static")
    x0 = HOME.copy()
    x0[4] = np.radians(88.0)
    xd0 = np.zeros(6)
    xd0[4] = 3.0
    with pytest.raises(SimulationError, match="gimbal"):
        m.simulate(np.zeros((400, 6)), DT, x0=x0, xd0=xd0)


# -- 1. legs leave their stroke ---------------------------------------------------------------
def test_end_stops_hold_the_legs(machine):
    """24 V open loop for 2 s drove the legs 100 mm past the +-25 mm stroke: the end stops hold
    them within 1 mm of the travel (the spring's 1e7 N/m against the ~560 N stall force of 24 V
    takes 0.06 mm), and the results say which legs touched and when."""
    res = machine.simulate(np.full((4000, 6), 24.0), DT)
    low, high = machine.leg_limits
    assert res.leg_lengths_integrated.max() < high.max() + 1e-3
    assert res.leg_lengths_integrated.max() > high.min() - 1e-3        # they did reach the stops
    stops = res.events["end_stop"]
    assert set(stops) == set(range(1, 7)) and all(0 < s["first_t_s"] < 2.0 for s in stops.values())
    assert res.events["voltage_saturated"] == {}                         # 24 V < the 60 V limit


def test_end_stops_as_errors(model):
    m = Machine(model, electrical="static", end_stops="error")
    with pytest.raises(SimulationError, match=r"t = .*leg .* reached its end stop") as info:
        m.simulate(np.full((4000, 6), 24.0), DT)
    assert 0 < info.value.result.t[-1] < 2.0


def test_absurd_voltage_stops_the_run(machine):
    """1e9 V sent the platform to z = 8.5 km with exit 0."""
    with pytest.raises(SimulationError, match="end stop"):
        machine.simulate(np.full((200, 6), 1e9), DT)


def test_heavy_platform_reports_saturation():
    """A 20 kg platform on Exp. 3 saturated the voltage with no word: the results give the
    fraction of the steps each leg spent at the limit, and the command line says it (measured
    here, static at 0.5 ms with the start transient: leg 1 12.7 % with 20 kg, 11.6 % with the
    paper's 1.13 kg platform)."""
    from stewart_sim.runs import run_experiment
    heavy = dataclasses.replace(P, platform_mass=20.0)
    run = run_experiment(3, dt=DT, electrical="static", params=heavy, simulations={"exact": ("A", "exact")})
    saturated = run.results["exact"].events["voltage_saturated"]
    assert set(saturated) == set(range(1, 7)) and max(saturated.values()) > 0.05
    from stewart_sim.runs import events_summary
    [line] = events_summary("Exp. 3", run.results["exact"].events)
    assert "voltage at the limit for leg 1" in line
    assert run.results["exact"].events["reference_clipped"] == {}


def test_clipped_references_are_reported():
    from stewart_sim.runs import run_experiment
    short = dataclasses.replace(P, stroke=0.005)
    run = run_experiment(1, dt=DT, electrical="static", params=short, simulations={"exact": ("A", "exact")})
    clipped = run.results["exact"].events["reference_clipped"]
    assert set(clipped) == set(range(1, 7)) and all(0.1 < f < 0.9 for f in clipped.values())


# -- 1. silent coercion ------------------------------------------------------------------------
@pytest.mark.parametrize("n_steps", [2.7, "10", True, -1])
def test_step_counts_must_be_whole_numbers(model, n_steps):
    with pytest.raises(ValueError, match="n_steps"):
        model.rk4(HOME, np.zeros(6), np.zeros(6), 1e-3, n_steps)


@pytest.mark.parametrize("bad", [np.zeros(6, dtype=bool), np.zeros(6, dtype=complex), ["0"] * 6, "012345", None])
def test_non_real_inputs_are_refused(model, bad):
    with pytest.raises(ValueError):
        model.mass_matrix(bad)
    with pytest.raises(ValueError):
        model.forward_dynamics(HOME, bad, np.zeros(6))


@pytest.mark.parametrize("leg_loop", [{"kp": 1}, 40000.0])
def test_leg_loop_must_be_a_leg_loop(model, leg_loop):
    with pytest.raises(ValueError, match="LegLoop"):
        Machine(model, leg_loop=leg_loop)
    with pytest.raises(ValueError, match="kp"):
        LegLoop(kp="1")


def test_csv_without_header_is_refused(tmp_path):
    """A CSV without a header row used to lose its first data row."""
    path = tmp_path / "measured.csv"
    path.write_text("0,267,267,267,267,267,267\n0.1,268,268,268,268,268,268\n")
    with pytest.raises(ValueError, match="header"):
        read_measured_csv(path)


def test_measured_file_in_metres_is_warned(tmp_path):
    path = tmp_path / "measured.csv"
    path.write_text("t_s,l1,l2,l3,l4,l5,l6\n0,0.267,0.267,0.267,0.267,0.267,0.267\n")
    with pytest.warns(UserWarning, match="implausible"):
        read_measured_csv(path)


def test_zero_actuator_inertia_is_refused():
    """Zero motor and screw inertia with static electrics raised ZeroDivisionError."""
    p = dataclasses.replace(P, motor_inertia=0.0, screw_inertia=0.0)
    with pytest.raises(ValueError, match="inertia"):
        Machine(Model(params=p), electrical="static")


# -- 3. bounded resources -----------------------------------------------------------------------
def test_too_many_steps_refused_before_allocating(machine):
    with pytest.raises(ValueError, match="steps"):
        machine.simulate(lambda t: np.zeros((len(t), 6)), DT, n_steps=10**12)


def test_memory_follows_the_records(machine):
    """Inputs as a function of time are evaluated chunk by chunk: 10x the steps at the same
    number of records allocates under 0.5 MB more (peak measured by tracemalloc, which traces
    numpy's allocations; a chunk of input rows and its temporaries take about 2.5 MB either way,
    where an (n_steps, 6) input alone was 19 MB for the longer run)."""
    volts = lambda t: np.tile([1.0, -1.0, 0.5, 0.0, 2.0, -2.0], (len(t), 1))    # noqa: E731
    machine.simulate(volts, 1e-4, n_steps=100, record_every=10)

    def peak(n_steps, record_every):
        tracemalloc.start()
        machine.simulate(volts, 1e-4, n_steps=n_steps, record_every=record_every)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    small, large = peak(40000, 200), peak(400000, 2000)
    assert large - small < 5e5, (small, large)


def test_records_stream_to_disk(machine, tmp_path):
    """With records_to the records go into .npy files as the run goes; the result's arrays are
    views of them, equal to an in-memory run's."""
    volts = np.tile([1.0, -1.0, 0.5, 0.0, 2.0, -2.0], (300, 1))
    in_memory = machine.simulate(volts, DT, record_every=7)
    streamed = machine.simulate(volts, DT, record_every=7, records_to=tmp_path / "long" / "run")
    assert isinstance(streamed.x.base, np.memmap) or isinstance(streamed.x, np.memmap)
    for name, series in in_memory.arrays().items():
        np.testing.assert_array_equal(getattr(streamed, name), series, err_msg=name)
    on_disk = np.load(tmp_path / "long" / "run.records.npy")
    np.testing.assert_array_equal(on_disk[:, :6], in_memory.x)


def _cli_error(argv, capsys):
    code = cli.main(argv)
    err = capsys.readouterr().err
    return code, err


def test_tiny_dt_is_exit_2(capsys):
    """`experiments 1 --dt 1e-9` ended with the kernel's out-of-memory killer."""
    code, err = _cli_error(["experiments", "1", "--dt", "1e-9", "--electrical", "static"], capsys)
    assert code == 2 and "steps" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("run", ["duration = 1e12", "dt = 1e-300"])
def test_huge_toml_runs_are_exit_2(tmp_path, capsys, run):
    path = tmp_path / "huge.toml"
    path.write_text(f'[model]\nelectrical = "static"\n[run]\n{run}\n')
    code, err = _cli_error(["simulate", str(path), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "run." in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_out_that_is_a_file_is_exit_2(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("")
    code, err = _cli_error(["experiments", "1", "--dt", "5e-4", "--electrical", "static", "--out", str(target)],
                           capsys)
    assert code == 2 and "--out" in err and "is a file" in err


def test_zero_inertia_toml_is_exit_2(tmp_path, capsys):
    path = tmp_path / "zero.toml"
    path.write_text('[model]\nelectrical = "static"\n[params]\nmotor_inertia = 0.0\nscrew_inertia = 0.0\n'
                    '[run]\ndt = 5e-4\n')
    code, err = _cli_error(["simulate", str(path)], capsys)
    assert code == 2 and "inertia" in err


def test_unwritable_cache_falls_back_with_a_warning(tmp_path):
    """With no writable cache folder (here: one under a file) import works, with a warning."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    env = dict(os.environ, STEWART_SIM_CACHE_DIR=str(blocker / "cache"))
    code = "from stewart_sim import Model; m = Model(); print(m.leg_lengths(m.params.home_pose)[0])"
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "not writable" in done.stderr and float(done.stdout) == pytest.approx(0.26718, abs=1e-5)


# -- 2. output folders that mix runs -------------------------------------------------------------
FAST = ["--electrical", "static", "--dt", "5e-4"]


def _set_of(folder):
    """The files of the run in place, as its manifest lists them, and that manifest's run id."""
    manifest = json.loads((folder / "stewart-sim-run.json").read_text())
    return set(manifest["files"]), manifest["run_id"]


def test_failed_simulate_keeps_the_older_set_and_its_own_records(tmp_path, capsys):
    """A failed simulate left its params.json beside an older run's CSV and NPZ, and kept
    nothing of what it computed."""
    good = tmp_path / "run.toml"
    good.write_text('[model]\nelectrical = "static"\n[input]\nkind = "voltage"\nvoltage = [1, 1, 1, 1, 1, 1]\n'
                    '[run]\ndt = 5e-4\nduration = 0.05\n')
    out = tmp_path / "out"
    assert cli.main(["simulate", str(good), "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    good.write_text(good.read_text().replace("voltage = [1, 1, 1, 1, 1, 1]", "voltage = [1e9, 1e9, 1e9, 1e9, 1e9, 1e9]"))
    assert cli.main(["simulate", str(good), "--out", str(out)]) == 1
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == before
    [partial] = [p for p in out.iterdir() if p.name.startswith("partial-")]
    assert {"run.params.json", "run.csv", "run.npz", "PARTIAL.txt"} <= {p.name for p in partial.iterdir()}
    with np.load(partial / "run.npz") as data:
        assert len(data["t"]) >= 1
    assert "end stop" in (partial / "PARTIAL.txt").read_text()


def test_a_smaller_run_removes_the_files_of_the_bigger_one(tmp_path):
    out = tmp_path / "out"
    assert cli.main(["experiments", "1", "2", *FAST, "--out", str(out)]) == 0
    assert (out / "experiment_2.csv").exists()
    assert cli.main(["experiments", "1", *FAST, "--out", str(out)]) == 0
    files, _ = _set_of(out)
    assert not (out / "experiment_2.csv").exists() and "experiment_2.csv" not in files
    assert {p.name for p in out.iterdir() if p.is_file() and not p.name.startswith(".")} == files | {
        "stewart-sim-run.json"}


INTERRUPTED = textwrap.dedent("""
    import sys
    from stewart_sim import cli
    sys.exit(cli.main(["experiments", "1", "2", "3", "--electrical", "static", "--dt", "2e-5",
                       "--omega", sys.argv[2], "--out", sys.argv[1]]))
""")


def _start(out, omega):
    return subprocess.Popen([sys.executable, "-c", INTERRUPTED, str(out), str(omega)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _omega_of_every_file(out):
    """The omega of params.json and of every experiment's NPZ in the folder's set."""
    files, _ = _set_of(out)
    omegas = {json.loads((out / "params.json").read_text())["omega_rad_s"]}
    for name in files:
        if name.endswith(".npz"):
            with np.load(out / name) as data:
                omegas.add(float(data["omega"]))
    return files, omegas


@pytest.mark.parametrize("delay", [0.1, 2.0, 4.0])
def test_sigint_mid_run_leaves_one_consistent_set(tmp_path, delay):
    """A SIGINT in the middle of `experiments` left experiments 1-2 of the new run beside 3 and
    cost.csv of the old.  Interrupted at several points after the run starts (each experiment
    takes about 2 s here), the folder holds the old set whole, and the new run's files are kept
    under partial-<run id>."""
    out = tmp_path / "out"
    assert cli.main(["experiments", "1", "2", "3", *FAST, "--omega", "3", "--out", str(out)]) == 0
    old_files, old_omegas = _omega_of_every_file(out)
    proc = _start(out, 2.5)
    assert "experiment 1 (" in proc.stderr.readline()         # the run has started
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=600)
    files, omegas = _omega_of_every_file(out)
    if proc.returncode == 0:                 # it finished before the signal: the new set, whole
        assert omegas == {2.5}
    else:
        assert proc.returncode == 130, err
        assert files == old_files and omegas == old_omegas == {3.0}
        [partial] = [p for p in out.iterdir() if p.name.startswith("partial-")]
        assert "KeyboardInterrupt" in (partial / "PARTIAL.txt").read_text()
        assert (partial / "params.json").is_file()
    assert not [p for p in out.iterdir() if p.name.startswith(".staging-")]


def test_two_concurrent_runs_leave_one_consistent_set(tmp_path):
    """Two runs into one folder at once used to interleave: the folder holds the complete set of
    one of them."""
    out = tmp_path / "out"
    procs = [_start(out, omega) for omega in (2.0, 2.5)]
    for proc in procs:
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err
    files, omegas = _omega_of_every_file(out)
    assert len(omegas) == 1 and omegas <= {2.0, 2.5}
    assert {"params.json", "cost.csv", "tracking.csv", "events.json"} | {
        f"experiment_{n}{s}" for n in (1, 2, 3)
        for s in (".csv", ".npz", ".png", "_pose.png", "_voltage.png", "_current.png")} == files


@pytest.mark.parametrize("rtol, atol", [(5e-324, 1e-12), (0.0, 1e-12), (1e-6, 0.0), (np.nan, 1e-12), (2.0, 1e-12)])
def test_solve_ivp_tolerances_are_checked(machine, rtol, atol):
    """A relative tolerance below double precision made LSODA grind for minutes on 2 GB."""
    with pytest.raises(ValueError, match="rtol"):
        machine.simulate(np.zeros((2, 6)), DT, method="LSODA", rtol=rtol, atol=atol)


def test_solve_ivp_never_grinds():
    """Steps under a nanosecond and absolute tolerances under 1e-15 are refused; a run that
    would take more than MAX_EVALUATIONS_PER_STEP evaluations in one step (1e200 V) stops with
    the step and why (it used to grind for hours)."""
    from stewart_sim.machine import MAX_EVALUATIONS_PER_STEP, SimulationError
    machine = Machine(Model(), electrical="static")
    with pytest.raises(ValueError, match="dt must be a number of seconds >= 1e-09"):
        machine.simulate(np.ones((3, 6)), 5e-324, method="LSODA")
    with pytest.raises(ValueError, match="atol a finite number >= 1e-15"):
        machine.simulate(np.ones((3, 6)), 1e-4, method="LSODA", atol=1e-300)
    with pytest.raises(SimulationError, match=f"more than {MAX_EVALUATIONS_PER_STEP} evaluations in one step"):
        with np.errstate(all="ignore"):
            machine.simulate(np.full((3, 6), 1e200), 1e-4, method="RK45")


def test_read_only_inputs_are_copied_not_compiled_apart():
    """A read-only pose is copied where it enters, so compiled code sees the one array type it
    was compiled (and cached) for; an empty batch of poses is refused by name."""
    from stewart_sim.checks import real_array
    x = Model().params.home_pose
    x.setflags(write=False)
    assert real_array("x", x).flags.writeable
    np.testing.assert_array_equal(Model().leg_lengths(x), Model().leg_lengths(x.copy()))
    with pytest.raises(ValueError, match=r"x must have shape \(n >= 1, 6\)"):
        Model().leg_lengths(np.zeros((0, 6)))
