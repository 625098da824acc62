"""The command line's edges (issue 15): every usage error is one line on stderr and exit 2;
TOML integers beyond 64 bits, files that export would overwrite, a home pose that cannot be
exported, inertias MuJoCo refuses, leg parts that do not fit, a record's row spacing that
cannot be replayed, and --chunk-size without --scheduler, each refused naming its cause.

Nothing here runs a simulation: each case is refused while its input is read."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stewart_sim.app import cli
from stewart_sim.app.config import config_from_data, load_config
from stewart_sim.app.trajectory_table import trajectory_from_table
from stewart_sim.core.errors import ArgumentError, ConfigError
from stewart_sim.io.mjcf import export_mjcf
from stewart_sim.model.model import Model
from stewart_sim.motion import trajectories
from stewart_sim.presets import paper
from support import message_lines

P = paper.params()
HUGE = "1" + "0" * 400
"""A TOML integer beyond a float (and beyond TOML's 64 bits)."""
RECORD_HEADER = (
    "t_s,"
    + ",".join(f"voltage{i}_V" for i in range(1, 7))
    + ","
    + ",".join(f"l{i}_mm" for i in range(1, 7))
)


def _one_line_error(capsys, *needles):
    """stderr of the last command: one line, an error, naming each needle; returned."""
    err = capsys.readouterr().err
    lines = message_lines(err)
    assert len(lines) == 1, err
    assert "error:" in lines[0] and "Traceback" not in err, err
    for needle in needles:
        assert needle in lines[0], err
    return lines[0]


def _toml(tmp_path, text, name="edge.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# -- 1. argparse's errors: one line ------------------------------------------------------------
@pytest.mark.parametrize(
    "argv, needle",
    [
        (["simulate"], "stewart-sim simulate: error: the following arguments are required"),
        (["bogus"], "stewart-sim: error: argument COMMAND: invalid choice: 'bogus'"),
        (["--no-such-option"], "stewart-sim: error: unrecognized arguments: --no-such-option"),
        (["sweep", "x.toml", "--workers", "0"], "--workers: must be a positive integer"),
        (["experiments", "4"], "unknown experiment '4'"),
        (["export", "urdf", "--out", "x.xml"], "invalid choice: 'urdf'"),
        (["animate", "r.npz", "--fps", "fast"], "--fps: must be a positive number"),
        ([], "stewart-sim: error: a command is required"),
    ],
)
def test_usage_errors_are_one_line(capsys, argv, needle):
    """argparse's own errors (a missing or unknown argument, a bad value) and no command at all:
    one line on stderr naming the problem and where --help is, exit 2, no usage block."""
    assert cli.main(argv) == 2
    line = _one_line_error(capsys, needle)
    assert "--help" in line and not line.startswith("usage:")


def test_help_still_prints_the_usage(capsys):
    assert cli.main(["export", "--help"]) == 0
    assert capsys.readouterr().out.startswith("usage: stewart-sim export")


def test_usage_error_one_line_from_python_m(tmp_path):
    """The installed command's path: ``python -m stewart_sim`` in a fresh interpreter."""
    done = subprocess.run(
        [sys.executable, "-m", "stewart_sim", "identify", "record.csv"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert done.returncode == 2
    assert message_lines(done.stderr) == [
        "stewart-sim identify: error: the following arguments are required: --fit "
        "(see stewart-sim identify --help)"
    ]


# -- 2. TOML integers beyond 64 bits ----------------------------------------------------------
@pytest.mark.parametrize(
    "text, key",
    [
        (f"[run]\ndt = {HUGE}\n", "run.dt"),
        (f"[run]\nrecord_every = {HUGE}\n", "run.record_every"),
        (f"[controller]\nkp = {HUGE}\n", "controller.kp"),
        (f'[controller]\nkind = "computed-torque"\nkp = -{HUGE}\n', "controller.kp"),
        (f"[input]\nomega = {HUGE}\n", "input.omega"),
        (f'[input]\nkind = "voltage"\nvoltage = [{HUGE}, 0, 0, 0, 0, 0]\n', "input.voltage[0]"),
        (f"[output]\ndpi = {HUGE}\n", "output.dpi"),
        (f"[params]\nplatform_mass = {HUGE}\n", "params.platform_mass"),
        (f"[params]\nplatform_inertia = [0.1, {HUGE}, 0.1]\n", "params.platform_inertia[1]"),
        (
            f'[trajectory]\nkind = "sum-of-sines"\nterms = [{{coordinate = "z", amplitude = 1, '
            f"harmonic = {HUGE}}}]\n",
            "trajectory.terms[0].harmonic",
        ),
        (
            f'[trajectory]\nkind = "sum-of-sines"\nomega = {HUGE}\n'
            'terms = [{coordinate = "z", amplitude = 1}]\n',
            "trajectory.omega",
        ),
        (
            f'[trajectory]\nkind = "minimum-jerk"\nto = [0, 0, {HUGE}, 0, 0, 0]\nduration = 1\n',
            "trajectory.to[2]",
        ),
        (
            f'[trajectory]\nkind = "waypoints"\ntimes = [0, {HUGE}]\n'
            "poses = [[0, 0, 0.3, 0, 0, 0], [0, 0, 0.3, 0, 0, 0]]\n",
            "trajectory.times[1]",
        ),
        (f"[workspace]\nresolution = {HUGE}\n", "workspace.resolution"),
        (f"[sizing]\ndt = {HUGE}\n", "sizing.dt"),
        (f"[linearize]\nn_frequencies = {2**63}\n", "linearize.n_frequencies"),
    ],
)
def test_integers_beyond_64_bits_are_refused_by_key(tmp_path, capsys, text, key):
    """Every numeric key path, [trajectory] tables and gains included: a ConfigError naming the
    dotted key (no OverflowError), exit 2 in one line, nothing written."""
    path = _toml(tmp_path, text)
    with pytest.raises(ConfigError, match="too large a number") as error:
        load_config(path)
    assert error.value.key == key
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    _one_line_error(capsys, str(path), f"{key} = ", "64-bit")
    assert not (tmp_path / "out").exists()


def test_largest_toml_integer_is_read_as_a_number(tmp_path):
    """2^63 - 1, TOML's largest integer, is a number like any other (here refused by its range,
    not by its size)."""
    path = _toml(tmp_path, f"[run]\nduration = {2**63 - 1}\n")
    with pytest.raises(ConfigError, match="run.duration") as error:
        load_config(path)
    assert "64-bit" not in str(error.value)


@pytest.mark.skipif(
    not hasattr(trajectories, "MAX_HARMONIC"), reason="Term has no harmonic bound here"
)
def test_trajectory_object_errors_are_named_as_table_keys(tmp_path):
    """An error of the trajectory object itself (Term, SumOfSines, Waypoints) names the key of
    the table (trajectory.terms[0].harmonic, trajectory.omega), not the class's field."""
    term = {"coordinate": "z", "amplitude": 1.0, "harmonic": 2**62}
    with pytest.raises(ArgumentError, match=r"^trajectory\.terms\[0\]\.harmonic = ") as error:
        trajectory_from_table({"kind": "sum-of-sines", "terms": [term]}, tmp_path, P.home_pose)
    assert error.value.argument == "trajectory.terms[0].harmonic"
    assert "Term." not in str(error.value)
    fast = {"kind": "sum-of-sines", "terms": [{"coordinate": "z", "amplitude": 1.0}]}
    with pytest.raises(ArgumentError, match=r"^trajectory\.omega: ") as error:
        trajectory_from_table({**fast, "omega": 1e300}, tmp_path, P.home_pose)
    assert "SumOfSines." not in str(error.value)
    with pytest.raises(ConfigError, match=r"input\.omega: ") as config_error:
        config_from_data({"input": {"omega": 1e300}}, tmp_path / "x.toml")
    assert config_error.value.key == "input.omega"


@pytest.mark.skipif(
    not hasattr(trajectories.Trajectory, "check_step"), reason="no Trajectory.check_step here"
)
def test_reference_faster_than_the_step_is_refused_as_run_dt(tmp_path):
    """A [trajectory] term at or beyond the Nyquist rate pi / run.dt: refused naming run.dt."""
    text = (
        '[trajectory]\nkind = "sum-of-sines"\nterms = [{coordinate = "z", amplitude = 1, '
        "harmonic = 200000}]\n[run]\ndt = 1e-5\n"
    )
    with pytest.raises(ConfigError, match=r"run\.dt = 1e-05 s .*Nyquist") as error:
        load_config(_toml(tmp_path, text))
    assert error.value.key == "run.dt"


@pytest.mark.parametrize(
    "table, key",
    [
        ('kind = "minimum-jerk"\nto = [0, 0, 1e300, 0, 0, 0]\nduration = 1\n', "trajectory.to"),
        (
            'kind = "waypoints"\ntimes = [0, 1]\n'
            "poses = [[0, 0, 0.3, 0, 0, 0], [0, 0, -0.3, 0, 0, 0]]\n",
            "trajectory.poses[1]",
        ),
    ],
)
def test_trajectory_pose_out_of_reach_is_named(tmp_path, capsys, table, key):
    """A pose of [trajectory] the legs cannot reach is refused while the file is read, naming
    its key (the run's own error named only 'x')."""
    path = _toml(tmp_path, f"[trajectory]\n{table}")
    assert cli.main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    _one_line_error(capsys, f"{path}: {key}: ")


# -- 3. export --out onto its own input --------------------------------------------------------
def test_export_refuses_to_overwrite_its_config(tmp_path, capsys, monkeypatch):
    """--out naming the --config file (as given, by another spelling, or through a link) is
    refused, exit 2 in one line, and the file is left as it was."""
    config = _toml(tmp_path, "[params]\nplatform_mass = 1.2\n", "X.toml")
    before = config.read_text()
    (tmp_path / "link.toml").symlink_to(config)
    monkeypatch.chdir(tmp_path)
    for out in ("X.toml", str(config), "missing/../X.toml", "link.toml"):
        assert cli.main(["export", "mjcf", "--out", out, "--config", "X.toml"]) == 2
        _one_line_error(capsys, "--out", "--config file", "overwritten")
        assert config.read_text() == before


def test_export_refuses_to_overwrite_a_file_its_config_reads(tmp_path, capsys):
    config = _toml(
        tmp_path,
        '[model]\nelectrical = "static"\n[input]\nkind = "voltage"\nfile = "volts.csv"\n',
    )
    volts = tmp_path / "volts.csv"
    volts.write_text("v1,v2,v3,v4,v5,v6\n0,0,0,0,0,0\n")
    assert cli.main(["export", "mjcf", "--out", str(volts), "--config", str(config)]) == 2
    _one_line_error(capsys, "volts.csv", "reads", "overwritten")
    assert volts.read_text() == "v1,v2,v3,v4,v5,v6\n0,0,0,0,0,0\n"


def test_export_refuses_a_folder_as_out(tmp_path, capsys):
    assert cli.main(["export", "mjcf", "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "--out", "is a folder")


# -- 4. export of a home pose that cannot be held ----------------------------------------------
def test_export_of_a_singular_home_pose_names_home_height(tmp_path, capsys):
    """home_height = 1e-5 (the parts made short enough to fit): the home pose is singular and
    the keyframe's holding forces undefined; exit 2 naming params.home_height (it was exit 1)."""
    short = "lower_leg_length = 0.01\nupper_leg_length = 0.01\nleg_travel = 0.001\n"
    config = _toml(tmp_path, f"[params]\nhome_height = 1e-5\n{short}")
    out = tmp_path / "x.xml"
    assert cli.main(["export", "mjcf", "--config", str(config), "--out", str(out)]) == 2
    _one_line_error(capsys, str(config), "params.home_height", "singularity")
    assert not out.exists()
    low = dataclasses.replace(
        P, home_height=1e-5, lower_leg_length=0.01, upper_leg_length=0.01, leg_travel=0.001
    )
    with pytest.raises(ArgumentError, match=r"^Params\.home_height = 1e-05 m: the home pose"):
        export_mjcf(Model(params=low))


def test_low_home_height_names_it_in_the_leg_part_message(tmp_path, capsys):
    """home_height = 1e-5 with the paper's leg parts: the lower part no longer fits, and the
    message says at which home_height."""
    config = _toml(tmp_path, "[params]\nhome_height = 1e-5\n")
    assert cli.main(["export", "mjcf", "--config", str(config), "--out", "x.xml"]) == 2
    _one_line_error(capsys, "params.lower_leg_length", "home_height = 1e-05 m")


def test_params_overrides_apply_together(tmp_path):
    """A lower home_height with leg parts that fit it, in one [params] table, is accepted: the
    overrides are checked together, not one at a time against the paper's other fields."""
    config = _toml(
        tmp_path,
        "[params]\nhome_height = 0.15\nlower_leg_length = 0.1\nupper_leg_length = 0.1\n",
    )
    params = load_config(config).machine.model.params
    assert (params.home_height, params.lower_leg_length) == (0.15, 0.1)


# -- 5. inertias and masses MuJoCo refuses -----------------------------------------------------
@pytest.mark.parametrize(
    "fields, match",
    [
        ({"platform_inertia": [1e-4, 1e-4, 1.0]}, r"platform_inertia .*not a rigid body's"),
        ({"platform_inertia": [1e-300] * 3}, r"platform_inertia must be positive, at least"),
        ({"platform_mass": 1e300}, r"platform_mass = 1e\+300 kg is beyond"),
    ],
)
def test_params_refuse_what_no_body_is(fields, match):
    with pytest.raises(ArgumentError, match=match):
        dataclasses.replace(P, **fields)


def test_export_refuses_masses_beyond_mujocos_range_by_key(tmp_path, capsys):
    """A mass Params takes but MuJoCo does not (1e11 kg): exit 2, naming the TOML key."""
    config = _toml(tmp_path, "[params]\nplatform_mass = 1e11\n")
    assert cli.main(["export", "mjcf", "--config", str(config), "--out", "x.xml"]) == 2
    _one_line_error(capsys, f"{config}: params.platform_mass:", "MuJoCo")


def test_inertia_at_the_rigid_limit_is_exported_loadable():
    """Iz above Ix + Iy by round-off (1e-12 relative, which Params accepts as a flat plate's):
    written as Ix + Iy, which MuJoCo's compiler takes (it refuses any excess)."""
    mujoco = pytest.importorskip("mujoco")
    p = dataclasses.replace(P, platform_inertia=[0.5, 0.5, 1.0 + 1e-12])
    xml = export_mjcf(Model(params=p))
    mj_model = mujoco.MjModel.from_xml_string(xml)
    inertia = mj_model.body("platform").inertia
    assert inertia[0] + inertia[1] >= inertia[2]
    assert np.allclose(inertia, [0.5, 0.5, 1.0], rtol=1e-9)


# -- 6. leg parts that cannot fit --------------------------------------------------------------
def test_leg_parts_of_100_m_are_refused():
    with pytest.raises(ArgumentError, match="lower_leg_length = 100 m is longer than the short"):
        dataclasses.replace(P, lower_leg_length=100.0, upper_leg_length=100.0)


def test_leg_travel_beyond_the_legs_is_refused_by_params():
    """With leg_travel beyond the legs' home length no part could ever fit (the check of the
    parts had nothing to compare with): Params refuses leg_travel, naming it."""
    with pytest.raises(ArgumentError, match=r"leg_travel = 0.5 m is not shorter") as error:
        dataclasses.replace(P, leg_travel=0.5, lower_leg_length=100.0, upper_leg_length=100.0)
    assert error.value.argument == "Params.leg_travel"


# -- 7. identify: a row spacing that cannot be replayed ----------------------------------------
def test_identify_names_the_records_row_spacing(tmp_path, capsys):
    """Rows 1e-12 s apart: the replay step (the spacing or a divisor) is below the shortest
    step; the error names the record and its spacing, not a 'dt' the user never gave."""
    t = np.arange(10) * 1e-12
    rows = np.column_stack([t, np.zeros((10, 6)), np.full((10, 6), 267.18)])
    record = tmp_path / "record.csv"
    np.savetxt(record, rows, delimiter=",", header=RECORD_HEADER, comments="", fmt="%.17g")
    argv = ["identify", str(record), "--fit", "screw_inertia", "--out", str(tmp_path / "o")]
    assert cli.main(argv) == 2
    line = _one_line_error(capsys, "record", "record.csv", "1e-12 s apart")
    assert not line.split("error: ", 1)[1].startswith("dt")
    assert not (tmp_path / "o").exists()


# -- 8. --chunk-size without --scheduler -------------------------------------------------------
@pytest.mark.parametrize(
    "option, value",
    [("--chunk-size", "4"), ("--scheduler-timeout", "5"), ("--workers-timeout", "5")],
)
def test_cluster_options_without_scheduler_are_refused(tmp_path, capsys, option, value):
    config = Path(tmp_path / "sweep.toml")
    assert cli.main(["sweep", str(config), option, value]) == 2
    _one_line_error(capsys, option, "--scheduler")
