"""The command line (stewart-sim), its result files and its TOML checks.

Runs use electrical = "static" and dt = 5e-4 s (an experiment in well under a second);
the example TOML runs as written (dynamic, dt = 2e-5 s, about 2 s).  Drawing a run's four
figures costs several times its simulation (test_figures draws and checks each): the leg figure
is drawn for real in the files of ``experiment_1`` (the PNG checked there); the tests of other
options record what they ask viz.plots.write_figures to draw instead (``figures_requested``).
"""

import csv
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import stewart_sim
from stewart_sim.analysis.metrics import format_cost_table
from stewart_sim.app import cli, runs
from stewart_sim.io import files, readers
from stewart_sim.io import series as io_series
from stewart_sim.presets import paper
from stewart_sim.presets.paper import SIMULATIONS
from stewart_sim.viz.plots import figure_names
from support import message_lines

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "simulate.toml"
FAST = ["--electrical", "static", "--dt", "5e-4"]
STROKE_MARGIN_M = 0.025 + 0.002


@pytest.fixture
def figures_requested(monkeypatch):
    """viz.plots.write_figures of the runs (app.runs) replaced by a recorder: [(stem, series,
    formats)] of each call; nothing is drawn."""
    calls = []

    def record(folder, stem, series, formats=("png",), dpi=None, kinds=None):
        calls.append((stem, series, tuple(formats)))
        return []

    monkeypatch.setattr(runs, "write_figures", record)
    return calls


@pytest.fixture(scope="module")
def experiment_1(tmp_path_factory):
    """`experiments 1`, its leg figure (experiment_1.png) drawn for real; the pose, voltage and
    current figures (plots.write_figures' own tests draw each) are files of their names."""
    out = tmp_path_factory.mktemp("exp1")
    draw = runs.write_figures

    def legs_drawn(folder, stem, series, formats=("png",), dpi=150, kinds=None):
        written = draw(folder, stem, series, formats, dpi, kinds=("legs",))
        others = [
            folder.path(name)
            for name in figure_names(stem, formats, ("pose", "voltage", "current"))
        ]
        for path in others:
            path.write_bytes(b"not drawn here")
        return written + others

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(runs, "write_figures", legs_drawn)
        assert cli.main(["experiments", "1", *FAST, "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("module", ["stewart_sim", "stewart_sim.app.cli"])
def test_help_of_python_m(monkeypatch, capsys, module):
    """`python -m stewart_sim --help` and `python -m stewart_sim.app.cli --help`, run as __main__
    by runpy as -m does, in this process (test_reliability's concurrent run imports the command
    line in a fresh interpreter)."""
    import runpy
    import warnings

    monkeypatch.setattr(sys, "argv", [module, "--help"])
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore", RuntimeWarning
        )  # runpy: stewart_sim.app.cli is already imported
        with pytest.raises(SystemExit) as done:
            runpy.run_module(module, run_name="__main__", alter_sys=True)
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: stewart-sim")
    for command in ("experiments", "simulate", "derive", "check-generated"):
        assert command in out


def test_no_command_is_usage_error(capsys):
    assert cli.main([]) == 2


def test_check_generated_passthrough_help(capfd):
    """Only --help: the derivation itself takes a minute."""
    assert cli.main(["check-generated", "--help"]) == 0
    assert "--check" in capfd.readouterr().out


def test_derive_passthrough_command(monkeypatch):
    calls = []
    monkeypatch.setattr(cli.subprocess, "call", lambda cmd: calls.append(cmd) or 3)
    assert cli.main(["derive", "--out", "x"]) == 3
    assert cli.main(["check-generated"]) == 3
    assert calls == [
        [sys.executable, "-m", "stewart_sim.derive", "--out", "x"],
        [sys.executable, "-m", "stewart_sim.derive", "--check"],
    ]


def test_version(capsys):
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"stewart-sim {stewart_sim.__version__}"
    assert stewart_sim.__version__[0].isdigit()


def test_example_config_is_shipped(capsys, tmp_path):
    """The example TOML comes with the package; printed, it is the repository's file."""
    assert cli.main(["example-config"]) == 0
    assert capsys.readouterr().out == EXAMPLE.read_text()


def test_experiment_files(experiment_1):
    for name in (
        "experiment_1.csv",
        "experiment_1.npz",
        "experiment_1.png",
        "cost.csv",
        "params.json",
        "tracking.csv",
        "events.json",
        *figure_names("experiment_1"),
    ):
        assert (experiment_1 / name).stat().st_size > 0, name
    assert (experiment_1 / "experiment_1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(experiment_1.glob(".*.tmp"))


def test_npz_finite_and_within_stroke(experiment_1):
    with np.load(experiment_1 / "experiment_1.npz") as data:
        home = data["home"]
        assert data["t"].shape[0] == data["reference"].shape[0]
        for name in SIMULATIONS:
            for field in ("x", "xd", "current", "voltage", "leg_lengths", "leg_lengths_integrated"):
                assert np.all(np.isfinite(data[f"{name}/{field}"])), (name, field)
            for field in ("leg_lengths", "leg_lengths_integrated"):
                assert np.all(np.abs(data[f"{name}/{field}"] - home) < STROKE_MARGIN_M), (
                    name,
                    field,
                )


def test_series_csv_columns(experiment_1):
    with open(experiment_1 / "experiment_1.csv", newline="") as f:
        header = next(csv.reader(f))
    assert header[0] == "t_s"
    for column in (
        "reference_l6_mm",
        "Sim-A_l1_mm",
        "Sim-B_l3_integrated_mm",
        "exact_z_m",
        "Sim-A_voltage1_V",
        "Sim-B_current6_A",
    ):
        assert column in header


def test_cost_csv_and_table(experiment_1, capsys):
    with open(experiment_1 / "cost.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["experiment", "comparison", "E_mm"]
    assert len(rows) == 3 and all(r["experiment"] == "1" for r in rows)
    assert all(float(r["E_mm"]) >= 0 for r in rows)
    table = format_cost_table(
        [(1, r["comparison"], float(r["E_mm"])) for r in rows],
        {1: "1-EXP(z)"},
        reference_columns=paper.table5_columns(),
    )
    assert "1-EXP(z)" in table and "paper T5: Sim-A vs robot" in table and "4.4337" in table


def test_params_json(experiment_1):
    record = json.loads((experiment_1 / "params.json").read_text())
    assert record["params"]["platform_mass"] == {"value": 1.1324, "unit": "kg", "doc": "m_up"}
    assert len(record["params"]["base_joints"]["value"]) == 6
    assert record["electrical"] == "static" and record["dt_s"] == 5e-4
    assert record["omega_rad_s"] == pytest.approx(np.pi)
    assert record["leg_loop"] == {
        "kp_V_per_m": 40000.0,
        "kd_V_s_per_m": 0.0,
        "voltage_limit_V": 60.0,
    }
    assert record["version"]["stewart_sim"] == stewart_sim.__version__
    assert len(record["version"].get("git_commit", "0" * 40).removesuffix("-dirty")) == 40


def test_csv_and_npz_carry_the_same_fields(experiment_1):
    """Read back, the CSV and the NPZ hold the same series (keys; values to the CSV's 10
    significant digits), velocities included."""
    from_csv = readers.read_series_csv(experiment_1 / "experiment_1.csv")
    from_npz = readers.read_series_npz(experiment_1 / "experiment_1.npz")
    assert sorted(from_csv) == sorted(from_npz)
    assert {"t", "reference", "exact/xd", "Sim-B/leg_lengths_integrated"} <= set(from_csv)
    for key, values in from_npz.items():
        np.testing.assert_allclose(from_csv[key], values, rtol=1e-9, atol=1e-12, err_msg=key)


def test_measured_file(experiment_1, tmp_path, capsys, figures_requested):
    with np.load(experiment_1 / "experiment_1.npz") as data:
        t, reference = data["t"], data["reference"]
    measured = tmp_path / "measured.csv"
    np.savetxt(
        measured,
        np.column_stack([t, 1e3 * reference]),
        delimiter=",",
        header="t_s,l1_mm,l2_mm,l3_mm,l4_mm,l5_mm,l6_mm",
        comments="",
    )
    out = tmp_path / "out"
    assert (
        cli.main(["experiments", "1", *FAST, "--out", str(out), "--measured", f"1={measured}"]) == 0
    )
    assert "Sim-A vs measured" in capsys.readouterr().out
    with open(out / "cost.csv", newline="") as f:
        costs = {r["comparison"]: float(r["E_mm"]) for r in csv.DictReader(f)}
    assert len(costs) == 5
    assert costs["Sim-A vs measured"] == pytest.approx(costs["Sim-A vs reference"], abs=1e-5)
    [(stem, series, formats)] = (
        figures_requested  # the figure of the run shows the measured lengths
    )
    assert stem == "experiment_1" and formats == ("png",)
    measured_t, measured_lengths = series.measured["measured"]
    np.testing.assert_allclose(measured_t, t, rtol=1e-12)
    np.testing.assert_allclose(measured_lengths, reference, atol=1e-12)


def test_lengths_from_pose(tmp_path, capsys, figures_requested):
    assert cli.main(["experiments", "1", *FAST, "--lengths", "pose", "--out", str(tmp_path)]) == 0
    assert "leg lengths pose" in capsys.readouterr().out
    assert json.loads((tmp_path / "params.json").read_text())["lengths_compared"] == "leg_lengths"
    [(_, series, _)] = figures_requested  # and the figures show those lengths
    assert series.lengths == "leg_lengths"


@pytest.mark.parametrize(
    "text, message",
    [
        ("t_s,a,b,c,d,e,f\n0,1,2,3,4,5\n", "columns"),
        ("t_s,a,b,c,d,e,f\n0,1,2,3,4,5,x\n", "not numeric"),
        ("t_s,a,b,c,d,e,f\n0,1,2,3,4,5,6\n0,1,2,3,4,5,6\n", "not strictly increasing"),
        ("t_s,a,b,c,d,e,f\n", "at least one data row"),
    ],
)
def test_measured_reader_errors(tmp_path, text, message):
    path = tmp_path / "bad_measured.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as info:
        readers.read_measured_csv(path)
    assert "bad_measured.csv" in str(info.value)


def test_bad_measured_file_is_exit_2(tmp_path, capsys):
    path = tmp_path / "bad_measured.csv"
    path.write_text("t,a,b,c,d,e,f\n0,1,2\n")
    assert (
        cli.main(["experiments", "1", *FAST, "--out", str(tmp_path), "--measured", f"1={path}"])
        == 2
    )
    assert "bad_measured.csv" in capsys.readouterr().err


def test_example_toml(tmp_path, capsys, figures_requested):
    """The example runs as written, to its end; its figures ([output] plot = true) are asked for
    (drawn for real by the same write_figures in ``experiment_1``)."""
    assert cli.main(["simulate", str(EXAMPLE), "--out", str(tmp_path)]) == 0
    assert "vs reference" in capsys.readouterr().out
    for suffix in (".csv", ".npz", ".params.json"):
        assert (tmp_path / f"simulate{suffix}").is_file(), suffix
    [(stem, series, formats)] = figures_requested
    assert stem == "simulate" and formats == ("png",) and list(series.results) == ["Sim-B"]
    with np.load(tmp_path / "simulate.npz") as data:
        assert np.all(np.isfinite(data["Sim-B/leg_lengths_integrated"]))
        assert data["t"][-1] == pytest.approx(2.0)


def test_toml_voltage_file(tmp_path):
    volts = np.tile([1.0, -1.0, 0.5, 0.0, 2.0, -2.0], (100, 1))
    np.savetxt(
        tmp_path / "volts.csv", volts, delimiter=",", header="v1,v2,v3,v4,v5,v6", comments=""
    )
    config = tmp_path / "open.loop.toml"
    config.write_text(
        '[model]\nelectrical = "static"\n[input]\nkind = "voltage"\nfile = "volts.csv"\n'
        '[run]\ndt = 5e-4\nrecord_every = 1\n[output]\ndir = "out"\nplot = false\n'
    )
    assert cli.main(["simulate", str(config)]) == 0
    with np.load(tmp_path / "out" / "open.loop.npz") as data:
        assert np.allclose(data["exact/voltage"][:-1], volts)
    assert (tmp_path / "out" / "open.loop.csv").is_file()
    assert not (tmp_path / "out" / "open.loop.png").exists()


def _write(tmp_path, text, name="bad.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, key",
    [
        ("[run]\ndt = 1e-5\nstep = 3\n", "run.step"),  # unknown key
        ("[runs]\ndt = 1e-5\n", "runs"),  # unknown section
        ('[run]\ndt = "1e-5"\n', "run.dt"),  # wrong type
        ("[output]\nplot = 1\n", "output.plot"),  # wrong type
        ("[run]\ndt = 0.0\n", "run.dt"),  # dt <= 0
        ("[run]\ndt = -1e-5\n", "run.dt"),
        ("[run]\ndt = 1e-3\n", "run.dt"),  # above the RK4 limit
        ("[run]\nduration = 0\n", "run.duration"),
        ('[model]\njacobian = "C"\n', "model.jacobian"),  # unknown option
        ('[model]\nelectrical = "quasi"\n', "model.electrical"),
        ("[params]\nplatform_mass = -1.0\n", "params.platform_mass"),  # Params validation
        ("[params]\nplatform_mas = 1.0\n", "params.platform_mas"),
        ("[params]\nbase_joints = [[0.1, 0.0, 0.0]]\n", "params.base_joints"),
        ('[input]\nkind = "experiment"\nnumber = 4\n', "input.number"),
        ('[input]\nkind = "voltage"\nvoltage = [1, 2]\n', "input.voltage"),
        (
            '[input]\nkind = "voltage"\nvoltage = [1, 1, 1, 1, 1, 1]\n[controller]\nkp = 1.0\n',
            "controller.kp",
        ),
        ("[controller]\nvoltage_limit = -5.0\n", "controller.voltage_limit"),
        ("[run\ndt = 1e-5\n", "TOML"),  # unreadable TOML
    ],
)
def test_bad_toml(tmp_path, capsys, text, key):
    path = _write(tmp_path, text)
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert key in err and str(path) in err, err
    assert len(message_lines(err)) == 1 and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_missing_toml(tmp_path, capsys):
    assert cli.main(["simulate", str(tmp_path / "none.toml")]) == 2
    assert "none.toml" in capsys.readouterr().err


def test_simulation_failure_is_exit_1(tmp_path, capsys, figures_requested):
    path = _write(
        tmp_path,
        '[model]\nelectrical = "static"\n[input]\nkind = "voltage"\n'
        "voltage = [1e6, -1e6, 1e6, -1e6, 1e6, -1e6]\n[run]\ndt = 5e-4\nduration = 0.5\n",
    )
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert (
        "SimulationError" in err and "end stop" in err and "t = " in err and "Traceback" not in err
    )
    assert len(message_lines(err)) == 1


class Boom(RuntimeError):
    pass


def test_atomic_open_leaves_no_partial_file(tmp_path):
    target = tmp_path / "table.csv"
    with pytest.raises(Boom):
        with files.atomic_open(target) as f:
            f.write("half a row,")
            raise Boom
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []
    target.write_text("old\n")
    with pytest.raises(Boom):
        with files.atomic_open(target) as f:
            f.write("new")
            raise Boom
    assert target.read_text() == "old\n"


def test_npz_write_failure_leaves_no_file(tmp_path, monkeypatch):
    def failing_savez(f, **arrays):
        f.write(b"PK partial zip")
        raise Boom("disk full")

    monkeypatch.setattr(io_series.np, "savez", failing_savez)
    target = tmp_path / "series.npz"
    with pytest.raises(Boom):
        io_series.write_npz(target, io_series.RunSeries(np.zeros(3), {}, None, "", np.zeros(6)))
    assert not target.exists() and list(tmp_path.iterdir()) == []
