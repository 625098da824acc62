"""The analyses of a TOML run file, with their files: the Python API behind ``stewart-sim
workspace``, ``size``, ``linearize`` and ``forward-kinematics``.

Each reads the machine of the file ([model], [params]) and its own section (config.ANALYSIS_KEYS),
writes its numbers (CSV, JSON) and a figure (PNG) into the output folder (default
<[output] dir>/<command>), all together or not at all (files.RunFolder), and returns an
``AnalysisOutcome``.  A bad value of the section is a
config.ConfigError naming the file and the key.

    from stewart_sim import analyses, config
    outcome = analyses.run_workspace(config.load_config("examples/workspace.toml"), out="ws")
    print("\\n".join(outcome.summary))
"""
import math
from dataclasses import dataclass

import numpy as np

from . import linearization, sizing, workspace
from .config import ConfigError
from .files import RunFolder, atomic_open, parameters_record, write_json
from .plots import save_png
from .readers import read_measured_csv
from .writers import SERIES_FIELDS, TIME_COLUMN


@dataclass
class AnalysisOutcome:
    result: object       # the analysis' result object
    summary: list        # lines to print
    written: list        # paths


def _section(config, name):
    """The config's Section of an analysis, or an empty one (all defaults)."""
    from .config import ANALYSIS_KEYS, Section
    return config.analyses.get(name) or Section(config.path, name, {}, ANALYSIS_KEYS[name])


def _vector(section, key, n, default):
    """An array of n finite numbers at ``key`` (default if absent), as floats."""
    if key not in section.table:
        return default
    value = section.table[key]
    if not (type(value) is list and len(value) == n and all(type(v) in (int, float) for v in value)
            and all(math.isfinite(v) for v in value)):
        raise section.error(key, f"must be an array of {n} finite numbers, got {value!r}")
    return np.array(value, dtype=float)


def _checked(section, call):
    """call(), its ValueError reported as the section's."""
    try:
        return call()
    except ValueError as e:
        raise ConfigError(f"{section.path}: [{section.name}] {e}") from None


def _folder(config, out, command):
    """The output folder: ``out``, else <[output] dir>/<command> (so that the commands of one
    file do not replace each other's files)."""
    return RunFolder(out if out is not None else config.out / command)


def _finish(folder, result, summary):
    return AnalysisOutcome(result, summary, [folder.final(n) for n in folder.names])


WORKSPACE_KINDS = ("constant-orientation", "orientation", "conditioning")


def run_workspace(config, out=None) -> AnalysisOutcome:
    """[workspace] kind = "constant-orientation" (orientation = [alpha, beta, gamma] rad,
    resolution), "orientation" (position = [x, y, z] m, resolution) or "conditioning" (plane,
    center = pose, extent, resolution): workspace.constant_orientation / orientation /
    conditioning_map, saved as <stem>.csv/.json/.png."""
    s = _section(config, "workspace")
    kind = s.get("kind", "string", "constant-orientation", WORKSPACE_KINDS)
    allowed = {"constant-orientation": ("orientation", "resolution"), "orientation": ("position", "resolution"),
               "conditioning": ("plane", "center", "extent", "resolution")}[kind]
    for key in s.table:
        if key not in ("kind", *allowed):
            raise s.error(key, f"is not a key of kind = {kind!r} (allowed: {', '.join(allowed)})")
    model = config.machine.model
    resolution = s.get("resolution", "integer", None, positive=True)
    options = {} if resolution is None else {"resolution": resolution}
    if kind == "constant-orientation":
        result = _checked(s, lambda: workspace.constant_orientation(
            model, _vector(s, "orientation", 3, np.zeros(3)), **options))
        summary = [f"constant-orientation workspace: {result.volume * 1e6:.4f} cm^3 +- {result.volume_error * 1e6:.2g}"
                   f" cm^3 ({result.method})"]
    elif kind == "orientation":
        result = _checked(s, lambda: workspace.orientation(model, _vector(s, "position", 3, None), **options))
        summary = [f"orientation workspace: {result.volume:.5g} rad^3 +- {result.volume_error:.2g} rad^3"]
    else:
        extent = s.get("extent", "number", None, positive=True)
        result = _checked(s, lambda: workspace.conditioning_map(
            model, s.get("plane", "string", "xy", tuple(workspace.PLANES)), _vector(s, "center", 6, None),
            extent, **options))
        values = result.condition[result.reachable & np.isfinite(result.condition)]
        summary = [f"conditioning over the {result.plane} plane: {values.min():.4g} to {values.max():.4g} "
                   f"on {int(result.reachable.sum())} reachable poses of {result.reachable.size}"]
    folder = _folder(config, out, "workspace")
    with folder:
        workspace.save(result, folder, config.path.stem)
    return _finish(folder, result, summary)


def run_sizing(config, out=None) -> AnalysisOutcome:
    """[sizing] dt (s between samples, default 1e-3), duration (s, default the trajectory's end,
    else 2 s), voltage_limit (V, default the controller's): the inverse dynamics of [trajectory]
    through the actuators (sizing.inverse_dynamics_of) and its sizing report, saved as
    <stem>.csv (the series), <stem>_sizing.csv (the table), .json and .png."""
    s = _section(config, "sizing")
    if config.trajectory is None or not hasattr(config.trajectory, "evaluate"):
        raise ConfigError(f"{config.path}: [sizing] needs a pose trajectory in [trajectory]")
    dt = s.get("dt", "number", 1e-3, positive=True, unit="s")
    end = getattr(config.trajectory, "end_time", None)
    duration = s.get("duration", "number", end or 2.0, positive=True, unit="s")
    if duration / dt > 1e7:
        raise s.error("dt", f"= {dt:g} s makes {duration / dt:.3g} samples over {duration:g} s (at most 1e7)")
    limit = s.get("voltage_limit", "number", getattr(config.controller, "voltage_limit", None), positive=True,
                  unit="V")
    t = np.arange(int(round(duration / dt)) + 1) * dt
    result = _checked(s, lambda: sizing.inverse_dynamics_of(config.machine, config.trajectory, t))
    report = sizing.sizing_report(result, limit)
    folder = _folder(config, out, "size")
    with folder:
        sizing.save(report, folder, config.path.stem)
    return _finish(folder, report, [report.text()])


def run_linearize(config, out=None) -> AnalysisOutcome:
    """[linearize] pose (default home), f_min_hz, f_max_hz, n_frequencies (default 0.1 Hz to 10
    kHz, 251): the machine linearized at the static hold of that pose, its modes and its
    frequency response from voltages to leg lengths, saved as <stem>_A.csv ... (linearization.save)."""
    s = _section(config, "linearize")
    machine = config.machine
    pose = _vector(s, "pose", 6, machine.model.params.home_pose)
    f_min = s.get("f_min_hz", "number", 0.1, positive=True, unit="Hz")
    f_max = s.get("f_max_hz", "number", 1e4, positive=True, unit="Hz")
    n = s.get("n_frequencies", "integer", 251, positive=True)
    if not f_max > f_min:
        raise s.error("f_max_hz", f"= {f_max:g} Hz must be above f_min_hz = {f_min:g} Hz")
    system = _checked(s, lambda: machine.linearize(x=pose))
    results = linearization.analyse(system, np.geomspace(f_min, f_max, n))
    what = ", ".join(f"{k} {v}" if k == "electrical" else str(v) for k, v in system.description.items())
    summary = [f"the machine at the static hold ({what}): {len(system.state_names)} states; modes "
               "(kind, frequency, damping ratio):"]
    summary += [f"  {m.kind:>11} {m.frequency_hz:12.6g} Hz  {m.damping_ratio:+.4f}" for m in results.modes]
    folder = _folder(config, out, "linearize")
    with folder:
        linearization.save(results, folder, config.path.stem)
    return _finish(folder, results, summary)


@dataclass
class ForwardKinematicsResult:
    t: np.ndarray        # (n,) s
    lengths: np.ndarray  # (n, 6) m
    poses: np.ndarray    # (n, 6) m, rad
    residual_m: float    # largest |l(X) - lengths|


def run_forward_kinematics(config, out=None) -> AnalysisOutcome:
    """[forward_kinematics] file (leg lengths: a measured file, readers.read_measured_csv), x0
    (the pose the first solve starts from, default home): the poses by Model.forward_kinematics,
    saved as <stem>_poses.csv (t_s and the pose columns), .json and .png."""
    s = _section(config, "forward_kinematics")
    if "file" not in s.table:
        raise s.error("file", "is missing: a CSV of leg lengths (t s, six legs in mm)")
    path = config.path.resolve().parent / s.get("file", "string", None)
    try:
        t, lengths = read_measured_csv(path)
    except OSError as e:
        raise s.error("file", f"cannot read {path}: {e.strerror or e}") from None
    except (ValueError, UnicodeDecodeError) as e:
        raise s.error("file", str(e)) from None
    model = config.machine.model
    poses = _checked(s, lambda: model.forward_kinematics(lengths, _vector(s, "x0", 6, None)))
    result = ForwardKinematicsResult(t, lengths, poses, float(np.abs(model.leg_lengths(poses) - lengths).max()))
    stem = f"{config.path.stem}_poses"
    folder = _folder(config, out, "forward-kinematics")
    with folder:
        columns = (TIME_COLUMN, *SERIES_FIELDS["x"].columns)
        with atomic_open(folder.path(f"{stem}.csv"), "w") as f:
            np.savetxt(f, np.column_stack([t, poses]), delimiter=",", fmt="%.12g", header=",".join(columns),
                       comments="")
        write_json(folder.path(f"{stem}.json"), parameters_record(
            model.params, command="forward-kinematics", file=str(path), samples=len(t),
            residual_m=result.residual_m, method="Newton's method with the exact dl/dX, each row from the last"))
        save_png(_pose_figure(t, poses, f"{path.name}: poses by forward kinematics"), folder.path(f"{stem}.png"))
    summary = [f"forward kinematics of {len(t)} samples: largest leg-length residual {result.residual_m:.3g} m"]
    return _finish(folder, result, summary)


def _pose_figure(t, poses, title):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9, 5.5))
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k, name in enumerate(("x", "y", "z")):
        top.plot(t, 1e3 * poses[:, k], label=name)
    for k, name in enumerate(("alpha", "beta", "gamma")):
        bottom.plot(t, np.degrees(poses[:, 3 + k]), label=name)
    top.set_ylabel("position (mm)")
    bottom.set_ylabel("angle (deg)")
    bottom.set_xlabel("t (s)")
    for ax in (top, bottom):
        ax.legend(loc="upper right")
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return fig
