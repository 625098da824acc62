"""Nothing silent: each failure a hostile user found, reproduced, gives a finite right answer or
a clear error (a ValueError or FloatingPointError naming the culprit; exit 2 or 1 with one line
on the command line).  Static electrical model and 0.5 ms steps unless a case needs otherwise.

The output-folder tests check which files a run leaves, not what its figures look like: their
runs write stand-in files under the figures' own names (``stand_in_figures``) instead of
drawing them (test_cli draws and checks a run's figures)."""

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import tracemalloc

import numpy as np
import pytest

from stewart_sim import Machine, Model, RunOptions, Start
from stewart_sim.analysis.metrics import cost
from stewart_sim.app import cli, runs
from stewart_sim.core.errors import SimulationError
from stewart_sim.io import files
from stewart_sim.io.readers import read_measured_csv
from stewart_sim.machine import machine as machine_module
from stewart_sim.machine.controllers import LegLoop
from stewart_sim.presets import paper
from stewart_sim.viz import plots
from support import message_lines, scaled_lengths

P = paper.params()
HOME = P.home_pose
DT = 5e-4


@pytest.fixture(scope="module")
def model():
    return Model("A", "exact", "lumped", params=P)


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
@pytest.mark.parametrize(
    "call",
    [
        "jacobian",
        "mass_matrix",
        "gravity",
        "energy",
        "inverse_dynamics",
        "leg_lengths",
        "initial_state",
    ],
)
def test_zero_length_leg_is_refused(model, machine, call):
    x = zero_length_leg_pose()
    calls = {
        "jacobian": lambda: model.jacobian(x),
        "mass_matrix": lambda: model.mass_matrix(x),
        "gravity": lambda: model.gravity(x),
        "energy": lambda: model.energy(x, np.zeros(6)),
        "inverse_dynamics": lambda: model.inverse_dynamics(x, np.zeros(6), np.zeros(6)),
        "leg_lengths": lambda: model.leg_lengths(x),
        "initial_state": lambda: machine.initial_state(Start(x=x)),
    }
    with pytest.raises(ValueError, match="out of reach"):
        calls[call]()


@pytest.mark.parametrize("call", ["forward_dynamics", "coriolis_vector"])
def test_huge_rates_are_an_error_not_nan(model, call):
    """Rates of 1e200 gave NaN: terms quadratic in the rates overflow, which is an error."""
    xd = np.full(6, 1e200)
    with pytest.raises(FloatingPointError, match="not finite"):
        {
            "forward_dynamics": lambda: model.forward_dynamics(HOME, xd, np.zeros(6)),
            "coriolis_vector": lambda: model.coriolis_vector(HOME, xd),
        }[call]()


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
    mm = scaled_lengths(P, k)
    x = HOME + np.r_[0.01, -0.005, 0.01, 0.1, -0.05, 0.2]
    x_mm = np.r_[k * x[:3], x[3:]]
    assert Model("A", "exact", "lumped", params=mm).conditioning(x_mm) == pytest.approx(
        model.conditioning(x), rel=1e-9
    )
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


# 0.2 m of travel: a leg may shorten to 67 mm, and Params wants the cylinder and the piston
# (massless legs here: their lengths do not enter the dynamics) no longer than that
LONG_TRAVEL = dataclasses.replace(P, leg_travel=0.2, lower_leg_length=0.05, upper_leg_length=0.05)


def test_simulation_stops_at_a_singularity(machine):
    """A simulation that reaches a singular pose stops with the time and the pose."""
    m = Machine(Model("A", "exact", "massless", params=LONG_TRAVEL), electrical="static")
    x0 = HOME.copy()
    x0[5] = np.radians(89.99)
    assert m.model.conditioning(x0) > 1e3
    with pytest.raises(
        SimulationError, match=r"t = 0 s\): the pose reached a singularity.*x = \["
    ) as info:
        m.simulate(np.zeros((400, 6)), DT, start=Start(x=x0))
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
    m = Machine(Model("A", "exact", "massless", params=LONG_TRAVEL), electrical="static")
    x0 = HOME.copy()
    x0[4] = np.radians(88.0)
    xd0 = np.zeros(6)
    xd0[4] = 3.0
    with pytest.raises(SimulationError, match="gimbal"):
        m.simulate(np.zeros((400, 6)), DT, start=Start(x=x0, xd=xd0))


# -- 1. legs leave their stroke ---------------------------------------------------------------
def test_end_stops_hold_the_legs(machine):
    """24 V open loop for 2 s drove the legs 100 mm past the +-25 mm stroke: the end stops hold
    them within 1 mm of the travel (the spring's 1e7 N/m against the ~560 N stall force of 24 V
    takes 0.06 mm), and the results say which legs touched and when."""
    res = machine.simulate(np.full((4000, 6), 24.0), DT)
    low, high = machine.leg_limits
    assert res.leg_lengths_integrated.max() < high.max() + 1e-3
    assert res.leg_lengths_integrated.max() > high.min() - 1e-3  # they did reach the stops
    stops = res.events["end_stop"]
    assert set(stops) == set(range(1, 7)) and all(0 < s["first_t_s"] < 2.0 for s in stops.values())
    assert res.events["voltage_saturated"] == {}  # open loop: no limit clips it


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
    from stewart_sim.app.runs import run_experiment

    heavy = dataclasses.replace(P, platform_mass=20.0)
    run = run_experiment(
        3, dt=DT, electrical="static", params=heavy, simulations={"exact": ("A", "exact")}
    )
    saturated = run.results["exact"].events["voltage_saturated"]
    assert set(saturated) == set(range(1, 7)) and max(saturated.values()) > 0.05
    from stewart_sim.app.runs import events_summary

    [line] = events_summary("Exp. 3", run.results["exact"].events)
    assert "voltage at the limit for leg 1" in line
    assert run.results["exact"].events["reference_clipped"] == {}


def test_clipped_references_are_reported():
    from stewart_sim.app.runs import run_experiment

    short = dataclasses.replace(P, stroke=0.005)
    run = run_experiment(
        1, dt=DT, electrical="static", params=short, simulations={"exact": ("A", "exact")}
    )
    clipped = run.results["exact"].events["reference_clipped"]
    assert set(clipped) == set(range(1, 7)) and all(0.1 < f < 0.9 for f in clipped.values())


# -- 1. silent coercion ------------------------------------------------------------------------
@pytest.mark.parametrize("n_steps", [2.7, "10", True, -1])
def test_step_counts_must_be_whole_numbers(model, n_steps):
    with pytest.raises(ValueError, match="n_steps"):
        model.rk4(HOME, np.zeros(6), np.zeros(6), 1e-3, n_steps)


@pytest.mark.parametrize(
    "bad", [np.zeros(6, dtype=bool), np.zeros(6, dtype=complex), ["0"] * 6, "012345", None]
)
def test_non_real_inputs_are_refused(model, bad):
    with pytest.raises(ValueError):
        model.mass_matrix(bad)
    with pytest.raises(ValueError):
        model.forward_dynamics(HOME, bad, np.zeros(6))


@pytest.mark.parametrize("leg_loop", [{"kp": 1}, 40000.0])
def test_leg_loop_must_be_a_leg_loop(machine, leg_loop):
    """The leg loop's gains are a LegLoop (the controller of track); anything else is refused by
    name."""
    home = machine.model.leg_lengths(HOME)
    with pytest.raises(
        ValueError, match="controller must be None, a built-in controller's name or gains object"
    ):
        machine.track(np.tile(home, (2, 1)), DT, controller=leg_loop)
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
    with pytest.raises(ValueError, match="inertia"):
        p = dataclasses.replace(P, motor_inertia=0.0, screw_inertia=0.0)
        Machine(Model(params=p), electrical="static")


# -- 3. bounded resources -----------------------------------------------------------------------
def test_too_many_steps_refused_before_allocating(machine):
    with pytest.raises(ValueError, match="steps"):
        machine.simulate(lambda t: np.zeros((len(t), 6)), DT, n_steps=10**12)


def test_memory_follows_the_records(machine, monkeypatch):
    """Inputs as a function of time are evaluated chunk by chunk (machine.CHUNK_STEPS steps, here
    2000 so that 10 chunks take few steps): 10x the steps at the same number of records
    allocates under 0.5 MB more (peak measured by tracemalloc, which traces numpy's allocations),
    where an (n_steps, 6) input alone would add 1.7 MB."""
    volts = lambda t: np.tile([1.0, -1.0, 0.5, 0.0, 2.0, -2.0], (len(t), 1))  # noqa: E731
    machine.simulate(volts, 1e-4, n_steps=100, options=RunOptions(record_every=10))
    chunk = 2000
    monkeypatch.setattr(machine_module, "CHUNK_STEPS", chunk)

    def peak(n_steps, record_every):
        options = RunOptions(record_every=record_every, progress=False)
        tracemalloc.start()
        machine.simulate(volts, 1e-4, n_steps=n_steps, options=options)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    small, large = peak(2 * chunk, 20), peak(20 * chunk, 200)  # 201 records each
    assert (
        20 - 2
    ) * chunk * 6 * 8 > 3 * 5e5  # what an input of every step would add, against the bound
    assert large - small < 5e5, (small, large)


def test_records_stream_to_disk(machine, tmp_path):
    """With records_to the records go into .npy files as the run goes; the result's arrays are
    views of them, equal to an in-memory run's."""
    volts = np.tile([1.0, -1.0, 0.5, 0.0, 2.0, -2.0], (300, 1))
    in_memory = machine.simulate(volts, DT, options=RunOptions(record_every=7))
    streamed = machine.simulate(
        volts, DT, options=RunOptions(record_every=7, records_to=tmp_path / "long" / "run")
    )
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
    assert code == 2 and "steps" in err and len(message_lines(err)) == 1


@pytest.mark.parametrize("run", ["duration = 1e12", "dt = 1e-300"])
def test_huge_toml_runs_are_exit_2(tmp_path, capsys, run):
    path = tmp_path / "huge.toml"
    path.write_text(f'[model]\nelectrical = "static"\n[run]\n{run}\n')
    code, err = _cli_error(["simulate", str(path), "--out", str(tmp_path / "out")], capsys)
    assert code == 2 and "run." in err and len(message_lines(err)) == 1 and "Traceback" not in err


def test_out_that_is_a_file_is_exit_2(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("")
    code, err = _cli_error(
        ["experiments", "1", "--dt", "5e-4", "--electrical", "static", "--out", str(target)], capsys
    )
    assert code == 2 and "--out" in err and "is a file" in err


def test_zero_inertia_toml_is_exit_2(tmp_path, capsys):
    path = tmp_path / "zero.toml"
    path.write_text(
        '[model]\nelectrical = "static"\n[params]\nmotor_inertia = 0.0\nscrew_inertia = 0.0\n'
        "[run]\ndt = 5e-4\n"
    )
    code, err = _cli_error(["simulate", str(path)], capsys)
    assert code == 2 and "inertia" in err


def test_unwritable_cache_falls_back_with_a_warning(tmp_path):
    """With no writable cache folder (here: one under a file) import works, with a warning."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    env = dict(os.environ, STEWART_SIM_CACHE_DIR=str(blocker / "cache"))
    code = (
        "from stewart_sim import Model, presets; m = Model(params=presets.paper.params()); "
        "print(m.leg_lengths(m.params.home_pose)[0])"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert "not writable" in done.stderr and float(done.stdout) == pytest.approx(0.26718, abs=1e-5)


# -- 2. output folders that mix runs -------------------------------------------------------------
FAST = ["--electrical", "static", "--dt", "5e-4"]
MANIFEST = files.RunFolder.MANIFEST


def stand_in_figures(
    folder, stem, series, formats=("png",), dpi=None, kinds=tuple(plots.FIGURE_KINDS)
):
    """viz.plots.write_figures without drawing: a small file under each figure's own name
    (plots.figure_names), so that a run's set of files is the one it writes with its figures."""
    paths = [folder.path(name) for name in plots.figure_names(stem, formats, kinds)]
    for path in paths:
        path.write_bytes(b"stand-in figure " + stem.encode())
    return paths


@pytest.fixture
def no_drawing(monkeypatch):
    monkeypatch.setattr(runs, "write_figures", stand_in_figures)


def _set_of(folder):
    """The files of the run in place, as its manifest lists them, and that manifest's run id."""
    manifest = json.loads((folder / MANIFEST).read_text())
    return set(manifest["files"]), manifest["run_id"]


def _contents(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def test_failed_simulate_keeps_the_older_set_and_its_own_records(tmp_path, capsys, no_drawing):
    """A failed simulate left its params.json beside an older run's CSV and NPZ, and kept
    nothing of what it computed."""
    good = tmp_path / "run.toml"
    good.write_text(
        '[model]\nelectrical = "static"\n[input]\nkind = "voltage"\nvoltage = [1, 1, 1, 1, 1, 1]\n'
        "[run]\ndt = 5e-4\nduration = 0.05\n"
    )
    out = tmp_path / "out"
    assert cli.main(["simulate", str(good), "--out", str(out)]) == 0
    before = _contents(out)
    assert "run.png" in before
    good.write_text(
        good.read_text().replace(
            "voltage = [1, 1, 1, 1, 1, 1]", "voltage = [1e9, 1e9, 1e9, 1e9, 1e9, 1e9]"
        )
    )
    assert cli.main(["simulate", str(good), "--out", str(out)]) == 1
    after = _contents(out)
    assert after == before
    [partial] = [p for p in out.iterdir() if p.name.startswith("partial-")]
    assert {"run.params.json", "run.csv", "run.npz", "PARTIAL.txt"} <= {
        p.name for p in partial.iterdir()
    }
    with np.load(partial / "run.npz") as data:
        assert len(data["t"]) >= 1
    assert "end stop" in (partial / "PARTIAL.txt").read_text()


@pytest.fixture(scope="module")
def old_set(tmp_path_factory):
    """A folder holding the complete set of `experiments 1 2 3 --omega 3` (stand-in figures),
    copied by each test that needs an older run in place (copy2 keeps the sizes and mtimes the
    manifest's stamps record)."""
    folder = tmp_path_factory.mktemp("old") / "out"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(runs, "write_figures", stand_in_figures)
        assert (
            cli.main(["experiments", "1", "2", "3", *FAST, "--omega", "3", "--out", str(folder)])
            == 0
        )
    return folder


def _copy_of(old_set, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(old_set, out)
    return out


def test_a_smaller_run_removes_the_files_of_the_bigger_one(old_set, tmp_path, no_drawing):
    out = _copy_of(old_set, tmp_path)
    assert (out / "experiment_2.csv").exists() and (out / "experiment_3_pose.png").exists()
    assert cli.main(["experiments", "1", *FAST, "--out", str(out)]) == 0
    files_, _ = _set_of(out)
    for n in (2, 3):
        assert not (out / f"experiment_{n}.csv").exists() and f"experiment_{n}.csv" not in files_
    assert {
        p.name for p in out.iterdir() if p.is_file() and not p.name.startswith(".")
    } == files_ | {MANIFEST}


def _omega_of_every_file(out):
    """The omega of params.json and of every experiment's NPZ in the folder's set."""
    files_, _ = _set_of(out)
    omegas = {json.loads((out / "params.json").read_text())["omega_rad_s"]}
    for name in files_:
        if name.endswith(".npz"):
            with np.load(out / name) as data:
                omegas.add(float(data["omega"]))
    return files_, omegas


def _no_staging(out):
    return not [p for p in out.iterdir() if p.name.startswith(".staging-")]


@pytest.mark.parametrize("when", ["experiments 1, 2, 3:", "written in"])
def test_sigint_mid_run_leaves_one_consistent_set(old_set, tmp_path, monkeypatch, no_drawing, when):
    """A SIGINT in the middle of `experiments` left experiments 1-2 of the new run beside 3 and
    cost.csv of the old.  A real SIGINT, sent to this process as the runs start (only the new
    params.json staged) or once the experiments' files are written (they are staged too, not
    yet cost.csv): exit 130, the folder holds the old set whole, and the new run's files are
    kept under partial-<run id>."""
    out = _copy_of(old_set, tmp_path)
    old_files, old_omegas = _omega_of_every_file(out)
    old_bytes = _contents(out)
    log = cli._log

    def interrupt_at(line):
        log(line)
        if line.startswith(when):
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(cli, "_log", interrupt_at)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert (
        cli.main(["experiments", "1", "2", "3", *FAST, "--omega", "2.5", "--out", str(out)]) == 130
    )
    files_, omegas = _omega_of_every_file(out)
    assert files_ == old_files and omegas == old_omegas == {3.0} and _contents(out) == old_bytes
    [partial] = [p for p in out.iterdir() if p.name.startswith("partial-")]
    assert "KeyboardInterrupt" in (partial / "PARTIAL.txt").read_text()
    staged = {p.name for p in partial.iterdir()}
    assert "params.json" in staged and ("experiment_1.npz" in staged) == (when == "written in")
    assert "cost.csv" not in staged
    assert _no_staging(out)


def test_sigint_during_the_commit_waits_for_the_new_set(old_set, tmp_path, monkeypatch, no_drawing):
    """A SIGINT while the files move into place (sent as the commit starts) is held until they
    are all there: exit 130, the new set whole and the old run's other files gone (experiment 1
    replacing experiments 1-3), nothing staged, no partial folder."""
    out = _copy_of(old_set, tmp_path)
    stale_files = files.RunFolder._stale_files

    def interrupted(self):
        os.kill(os.getpid(), signal.SIGINT)
        return stale_files(self)

    monkeypatch.setattr(files.RunFolder, "_stale_files", interrupted)
    assert cli.main(["experiments", "1", *FAST, "--omega", "2.5", "--out", str(out)]) == 130
    files_, omegas = _omega_of_every_file(out)
    assert (
        omegas == {2.5}
        and "experiment_1.npz" in files_
        and not any("experiment_2" in f for f in files_)
    )
    assert {p.name for p in out.iterdir() if not p.name.startswith(".")} == files_ | {MANIFEST}
    assert _no_staging(out)


SCRIPT = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from stewart_sim.app import cli, runs
    from stewart_sim.io import files
    from stewart_sim.viz import plots

    def stand_in_figures(folder, stem, series, formats=("png",), dpi=None,
    kinds=tuple(plots.FIGURE_KINDS)):
        paths = [folder.path(name) for name in plots.figure_names(stem, formats, kinds)]
        for path in paths:
            path.write_bytes(b"stand-in figure " + stem.encode())
        return paths
    runs.write_figures = stand_in_figures
    out, omega, sync = sys.argv[1:4]
    commit = files.RunFolder.commit

    def together(self):                    # wait (up to 2 min) for the other run to be ready too
        Path(sync, f"ready-{omega}").touch()
        deadline = time.monotonic() + 120
        while len(list(Path(sync).glob("ready-*"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.005)
        return commit(self)
    files.RunFolder.commit = together
    sys.exit(cli.main(["experiments", "1", "2", "--electrical", "static", "--dt", "5e-4",
                       "--omega", omega, "--out", out]))
""")


def test_two_concurrent_runs_leave_one_consistent_set(tmp_path, monkeypatch, no_drawing):
    """Two runs into one folder at once used to interleave: the folder holds the complete set of
    one of them.  One run in a process of its own, one in this process; each is held, once it has
    staged every file, until the other has too, and then both commit at the same moment."""
    out, sync = tmp_path / "out", tmp_path / "sync"
    sync.mkdir()
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(out), "2.0", str(sync)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    commit = files.RunFolder.commit

    def together(self):
        (sync / "ready-2.5").touch()
        deadline = time.monotonic() + 120
        while len(list(sync.glob("ready-*"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.005)
        return commit(self)

    monkeypatch.setattr(files.RunFolder, "commit", together)
    try:
        here = cli.main(["experiments", "1", "2", *FAST, "--omega", "2.5", "--out", str(out)])
        _, err = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert here == 0 and proc.returncode == 0, err
    assert len(list(sync.glob("ready-*"))) == 2
    files_, omegas = _omega_of_every_file(out)
    assert len(omegas) == 1 and omegas <= {2.0, 2.5}
    assert {"params.json", "cost.csv", "tracking.csv", "events.json"} | {
        f"experiment_{n}{s}"
        for n in (1, 2)
        for s in (".csv", ".npz", ".png", "_pose.png", "_voltage.png", "_current.png")
    } == files_
    assert {p.name for p in out.iterdir() if not p.name.startswith(".")} == files_ | {MANIFEST}


# -- 2. a previous run's manifest, edited or stale, removes nothing but that run's own files
# --------
TINY = (
    '[model]\nelectrical = "static"\n[input]\nkind = "voltage"\nvoltage = [1, 1, 1, 1, 1, 1]\n'
    "[run]\ndt = 5e-4\nduration = 0.005\n[output]\nplot = false\n"
)


def _tiny_run(tmp_path, out, stem="run"):
    """`simulate` of a 10-step open-loop run into ``out`` (stem.csv, .npz, .params.json,
    .events.json); its exit code."""
    path = tmp_path / f"{stem}.toml"
    path.write_text(TINY)
    return cli.main(["simulate", str(path), "--out", str(out)])


def _edit_manifest(out, edit):
    manifest = json.loads((out / MANIFEST).read_text())
    edit(manifest)
    (out / MANIFEST).write_text(json.dumps(manifest))


def _stamp(path):
    info = os.stat(path)
    return [info.st_size, info.st_mtime_ns]


def test_an_edited_manifest_cannot_remove_files_outside_the_folder(tmp_path):
    """A manifest listing "../victim.txt" and an absolute path, with stamps that match them, made
    the next run delete them: only plain names in the folder are a previous run's files."""
    out = tmp_path / "out"
    assert _tiny_run(tmp_path, out) == 0
    victim = tmp_path / "victim.txt"
    victim.write_text("not a run's file\n")
    elsewhere = tmp_path / "elsewhere" / "absolute.txt"
    elsewhere.parent.mkdir()
    elsewhere.write_text("nor this one\n")

    def add_victims(manifest):
        for name, path in (("../victim.txt", victim), (str(elsewhere), elsewhere)):
            manifest["files"].append(name)
            manifest["stamps"][name] = _stamp(path)

    _edit_manifest(out, add_victims)
    assert _tiny_run(tmp_path, out, "other") == 0
    assert victim.read_text() == "not a run's file\n" and elsewhere.read_text() == "nor this one\n"
    assert (
        not (out / "run.csv").exists() and (out / "other.csv").exists()
    )  # the run's own files did go
    assert _no_staging(out)


@pytest.mark.parametrize(
    "text",
    ['{"files": 5}', '{"files": ["run.csv"], "stamps": [1, 2]}', "[1, 2, 3]", '{"run_id": "x"', ""],
)
def test_a_malformed_manifest_is_ignored(tmp_path, text):
    """A manifest that is not the one a run writes (a number for the files, a list for the stamps,
    not an object, not JSON, empty) is no list of files to remove: the run completes (exit 0),
    leaves nothing staged and writes a manifest of its own."""
    out = tmp_path / "out"
    assert _tiny_run(tmp_path, out) == 0
    (out / MANIFEST).write_text(text)
    assert _tiny_run(tmp_path, out, "other") == 0
    assert _no_staging(out) and (out / "run.csv").exists()  # no manifest: nothing known to remove
    files_, _ = _set_of(out)
    assert "other.csv" in files_ and all((out / name).is_file() for name in files_)


def test_a_file_the_user_replaced_is_not_removed(tmp_path):
    """The manifest stamps each file with its size and mtime; a previous run's file replaced by
    the user (the same name, other content: another size, or the same size written later) is the
    user's: the next run removes the previous run's other files, not those."""
    out = tmp_path / "out"
    assert _tiny_run(tmp_path, out) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["stamps"] == {name: _stamp(out / name) for name in manifest["files"]}
    (out / "run.csv").write_text("t_s,my own notes\n0,kept\n")
    npz = out / "run.npz"
    size, mtime_ns = _stamp(npz)
    npz.write_bytes(b"u" * size)  # the same size, written a second later
    os.utime(npz, ns=(mtime_ns + 10**9, mtime_ns + 10**9))
    assert _tiny_run(tmp_path, out, "other") == 0
    assert (
        out / "run.csv"
    ).read_text() == "t_s,my own notes\n0,kept\n" and npz.read_bytes() == b"u" * size
    assert not (out / "run.params.json").exists() and not (out / "run.events.json").exists()
    files_, _ = _set_of(out)
    assert "run.csv" not in files_ and "other.csv" in files_


@pytest.mark.parametrize(
    "rtol, atol", [(5e-324, 1e-12), (0.0, 1e-12), (1e-6, 0.0), (np.nan, 1e-12), (2.0, 1e-12)]
)
def test_solve_ivp_tolerances_are_checked(machine, rtol, atol):
    """A relative tolerance below double precision made LSODA grind for minutes on 2 GB."""
    with pytest.raises(ValueError, match="rtol"):
        machine.simulate(
            np.zeros((2, 6)), DT, options=RunOptions(method="LSODA", rtol=rtol, atol=atol)
        )


def test_solve_ivp_never_grinds(machine, monkeypatch):
    """Steps under a nanosecond and absolute tolerances under 1e-15 are refused; a run that
    would take more than MAX_EVALUATIONS_PER_STEP evaluations in one step (1e200 V) stops with
    the step and why (it used to grind for hours).  The guard is checked with its limit set to
    500 evaluations (the default 100000 takes as many Python calls of the derivative)."""
    assert machine_module.MAX_EVALUATIONS_PER_STEP == 100000
    with pytest.raises(ValueError, match="dt must be a number of seconds >= 1e-09"):
        machine.simulate(np.ones((3, 6)), 5e-324, options=RunOptions(method="LSODA"))
    with pytest.raises(ValueError, match="atol a finite number >= 1e-15"):
        machine.simulate(np.ones((3, 6)), 1e-4, options=RunOptions(method="LSODA", atol=1e-300))
    monkeypatch.setattr(machine_module, "MAX_EVALUATIONS_PER_STEP", 500)
    with pytest.raises(SimulationError, match="more than 500 evaluations in one step") as info:
        with np.errstate(all="ignore"):
            machine.simulate(np.full((3, 6), 1e200), 1e-4, options=RunOptions(method="RK45"))
    assert info.value.step == 0 and len(info.value.result.t) == 1


def test_read_only_inputs_are_copied_not_compiled_apart():
    """A read-only pose is copied where it enters, so compiled code sees the one array type it
    was compiled (and cached) for; an empty batch of poses is refused by name."""
    from stewart_sim.core.checks import real_array

    model = Model(params=P)
    x = np.array(model.params.home_pose)
    x.setflags(write=False)
    assert real_array("x", x).flags.writeable
    np.testing.assert_array_equal(model.leg_lengths(x), model.leg_lengths(x.copy()))
    with pytest.raises(ValueError, match=r"x must have shape \(n >= 1, 6\)"):
        model.leg_lengths(np.zeros((0, 6)))
