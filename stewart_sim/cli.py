"""stewart-sim: the paper's experiments, TOML-described runs, and the derivation.

    stewart-sim experiments [1|2|3|all ...] [--out DIR] [--omega W] [--dt S] [--electrical E]
                            [--legs L] [--measured N=FILE ...] [--record-every K]
    stewart-sim simulate CONFIG.toml [--out DIR]
    stewart-sim derive [...]            # python -m derive [...]
    stewart-sim check-generated [...]   # python -m derive --check [...]

Exit codes: 0 success, 2 bad input (arguments, TOML, input files; one line on stderr),
1 failure while running (e.g. a simulation that diverges).  Units: s, m, rad, V, A; leg
lengths in files and tables are in mm where the column or header says so.
"""
import argparse
import dataclasses
import math
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

from . import plots, results
from .experiments import (DEFAULT_OMEGA, DURATION_S, EXPERIMENTS, SIMULATIONS, cost, cost_table,
                          reference_lengths, run_experiment)
from .kernels import ANGULAR_VELOCITY_MAPS, JACOBIANS
from .machine import ELECTRICAL, LegLoop, Machine
from .model import Model
from .params import LEG_MODELS, Params

LENGTHS = {"integrated": "leg_lengths_integrated", "pose": "leg_lengths"}
"""Leg lengths to compare and plot: integrated from ldd = J Xdd + Jdot Xd [66] (the paper's
Figure 9, and what the leg loop feeds back), or from the pose X by [6]."""
OMEGA_NOTE = "omega in rad/s; default pi, the reading of MODEL 9 (the paper prints 1, a pi lost)"
PASSTHROUGH = {"derive": [], "check-generated": ["--check"]}
ROOT = Path(__file__).resolve().parent.parent


class UsageError(Exception):
    """Bad input from the user: reported as one line on stderr, exit code 2."""


def default_record_every(dt):
    """Steps per record for about one record per millisecond (as run_experiment)."""
    return max(1, int(round(1e-3 / dt)))


def leg_loop_record(loop):
    return {"kp_V_per_m": loop.kp, "kd_V_s_per_m": loop.kd, "voltage_limit_V": loop.voltage_limit}


def check_step(machine, dt, name):
    """UsageError unless 0 < dt <= the machine's RK4 stability limit (s)."""
    try:
        machine.check_step(dt)
    except ValueError as e:
        raise UsageError(f"{name}: {e}") from None


def _read(reader, path, what):
    """reader(path), with a missing or malformed file as a UsageError naming ``what``."""
    try:
        return reader(path)
    except OSError as e:
        raise UsageError(f"{what}: cannot read {path}: {e.strerror or e}") from None
    except (ValueError, UnicodeDecodeError) as e:
        raise UsageError(f"{what}: {e}") from None


def _wrote(paths):
    print("wrote " + ", ".join(str(p) for p in paths), file=sys.stderr)


# -- experiments --------------------------------------------------------------------------
def _experiment_argument(text):
    if text != "all" and text not in {str(n) for n in EXPERIMENTS}:
        raise argparse.ArgumentTypeError(f"unknown experiment {text!r}; choose from "
                                         f"{', '.join(map(str, EXPERIMENTS))} or all")
    return text


def _measured_argument(text):
    number, sep, path = text.partition("=")
    if not sep or not path or number.strip() not in {str(n) for n in EXPERIMENTS}:
        raise argparse.ArgumentTypeError(f"expected N=FILE with N one of {', '.join(map(str, EXPERIMENTS))}, "
                                         f"got {text!r}")
    return int(number), Path(path)


def _omega_argument(text):
    value = math.pi if text.strip().lower() == "pi" else float(text)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of rad/s, got {text!r}")
    return value


def _positive_int(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def run_experiments(args):
    """Run the chosen experiments; write series, figures, the cost table and the parameters."""
    numbers = sorted({n for w in args.which for n in (EXPERIMENTS if w == "all" else [int(w)])})
    measured = {}
    for n, path in args.measured:
        t, legs_m = _read(results.read_measured_csv, path, "--measured")
        if t[-1] < 0 or t[0] > DURATION_S:
            raise UsageError(f"--measured {n}={path}: its times {t[0]:g}..{t[-1]:g} s miss the run's 0..{DURATION_S:g} s")
        measured[n] = (t, legs_m)
    params, leg_loop = Params.paper(), LegLoop()
    model = Model(params=params, legs=args.legs)
    check_step(Machine(model, args.electrical), args.dt, "--dt")
    record_every = args.record_every or default_record_every(args.dt)
    home = model.leg_lengths(params.home_pose)
    lengths = LENGTHS[args.lengths]
    out = Path(args.out)
    written = [out / "params.json"]
    results.write_json(written[0], results.parameters_record(
        params, command="experiments", experiments=numbers, omega_rad_s=args.omega, omega_note=OMEGA_NOTE,
        dt_s=args.dt, duration_s=DURATION_S, record_every=record_every, electrical=args.electrical,
        legs=args.legs, simulations={k: {"jacobian": j, "angular_velocity": w} for k, (j, w) in SIMULATIONS.items()},
        leg_loop=leg_loop_record(leg_loop), lengths_compared=lengths,
        measured={n: str(p) for n, p in args.measured}))
    runs = []
    for n in numbers:
        name = EXPERIMENTS[n].name
        print(f"experiment {n} ({name}): {', '.join(SIMULATIONS)}, dt = {args.dt:g} s, "
              f"electrical = {args.electrical} ...", file=sys.stderr, flush=True)
        start = time.perf_counter()
        run = run_experiment(n, omega=args.omega, dt=args.dt, electrical=args.electrical,
                             record_every=record_every, params=params, legs=args.legs, leg_loop=leg_loop)
        stem = f"experiment_{n}"
        results.write_series_csv(out / f"{stem}.csv", run.t, run.results, run.reference)
        results.write_series_npz(out / f"{stem}.npz", run.t, run.results, run.reference,
                                 experiment=n, omega=run.omega, dt=args.dt, home=home)
        series = {"reference": (run.t, run.reference)}
        series.update({k: (run.t, getattr(run.results[k], lengths)) for k in ("Sim-A", "Sim-B")})
        if n in measured:
            series["measured"] = measured[n]
        plots.plot_legs(out / f"{stem}.png", f"{name}, omega = {run.omega:.6g} rad/s; leg lengths "
                        f"{args.lengths}", home, series)
        written += [out / f"{stem}{suffix}" for suffix in (".csv", ".npz", ".png")]
        print(f"experiment {n}: done in {time.perf_counter() - start:.1f} s", file=sys.stderr)
        runs.append(run)
    rows = cost_table(runs, lengths=lengths, measured=measured)
    results.write_cost_csv(out / "cost.csv", rows)
    written.append(out / "cost.csv")
    print(results.format_cost_table(
        rows, {n: EXPERIMENTS[n].name for n in numbers},
        title=f"Cost E [70] in mm, leg lengths {args.lengths}; omega = {args.omega:.6g} rad/s, "
              f"dt = {args.dt:g} s, electrical = {args.electrical}, legs = {args.legs}"))
    _wrote(written)
    return 0


# -- simulate: the TOML file ------------------------------------------------------------
SECTIONS = ("model", "params", "input", "controller", "run", "output")
_TOML_TYPES = {bool: "boolean", int: "integer", float: "float", str: "string", list: "array", dict: "table"}


def _toml_type(value):
    return _TOML_TYPES.get(type(value), type(value).__name__)


class Section:
    """One table of the TOML file, checked key by key; errors name the file and the key."""

    def __init__(self, path, name, table, allowed, note=""):
        self.path, self.name, self.table = path, name, table
        for key in table:
            if key not in allowed:
                raise self.error(key, f"is not a known key{note} (allowed: {', '.join(allowed)})")

    def error(self, key, message):
        return UsageError(f"{self.path}: {self.name}.{key} {message}")

    def get(self, key, kind, default, choices=None, positive=False, unit=""):
        """The value of ``key`` (``default`` if absent) checked to be a ``kind`` ("number",
        "integer", "string", "boolean"), one of ``choices``, and > 0 if ``positive``."""
        if key not in self.table:
            return default
        value = self.table[key]
        ok = {"number": type(value) in (int, float), "integer": type(value) is int,
              "string": type(value) is str, "boolean": type(value) is bool}[kind]
        if not ok:
            raise self.error(key, f"must be a {kind}, got {_toml_type(value)} {value!r}")
        if kind == "number":
            value = float(value)
            if not math.isfinite(value):
                raise self.error(key, f"must be a finite number, got {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        if positive and not value > 0:
            raise self.error(key, f"must be > 0{' ' + unit if unit else ''}, got {value!r}")
        return value


def _is_number_array(value):
    if type(value) is list:
        return len(value) > 0 and all(_is_number_array(v) for v in value)
    return type(value) in (int, float)


def _params(path, table):
    """Params.paper() with the [params] overrides, each checked by Params' own validation."""
    params = Params.paper()
    names = [f.name for f in dataclasses.fields(Params)]
    section = Section(path, "params", table, names)
    for key, value in table.items():
        array = np.ndim(getattr(params, key)) > 0
        if not (_is_number_array(value) if array else type(value) in (int, float)):
            kind = "array of numbers" if array else "number"
            raise section.error(key, f"must be a{'n' if array else ''} {kind}, got {_toml_type(value)} {value!r}")
        try:
            params = dataclasses.replace(params, **{key: value})
        except ValueError as e:
            message = str(e).removeprefix(f"Params.{key}").lstrip(": ")
            raise section.error(key, message) from None
    return params


@dataclasses.dataclass
class Config:
    """A run described by a TOML file (see examples/simulate.toml); paths are absolute."""
    path: Path
    model: dict          # jacobian, angular_velocity, legs, electrical
    params: Params
    input: dict          # kind, and number + omega (experiment) or voltage / file (voltage)
    leg_loop: LegLoop
    dt: float            # s
    duration: float      # s
    record_every: int
    out: Path
    outputs: dict        # csv, npz, plot: bool


def load_config(path):
    """Read and check a TOML run description; UsageError naming the file and the key."""
    path = Path(path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise UsageError(f"cannot read {path}: {e.strerror or e}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise UsageError(f"{path}: not valid TOML: {e}") from None
    for key, value in data.items():
        if key not in SECTIONS:
            raise UsageError(f"{path}: {key} is not a known section (allowed: {', '.join(SECTIONS)})")
        if type(value) is not dict:
            raise UsageError(f"{path}: {key} must be a table ([{key}]), got {_toml_type(value)}")
    here = path.resolve().parent

    m = Section(path, "model", data.get("model", {}), ("jacobian", "angular_velocity", "legs", "electrical"))
    model = {"jacobian": m.get("jacobian", "string", "A", JACOBIANS),
             "angular_velocity": m.get("angular_velocity", "string", "exact", ANGULAR_VELOCITY_MAPS),
             "legs": m.get("legs", "string", "lumped", LEG_MODELS),
             "electrical": m.get("electrical", "string", "dynamic", ELECTRICAL)}
    params = _params(path, data.get("params", {}))

    table = data.get("input", {})
    kind = Section(path, "input", table, ("kind", "number", "omega", "voltage", "file")).get(
        "kind", "string", "experiment", ("experiment", "voltage"))
    allowed = ("kind", "number", "omega") if kind == "experiment" else ("kind", "voltage", "file")
    i = Section(path, "input", table, allowed, note=f" for kind = {kind!r}")
    inputs = {"kind": kind}
    if kind == "experiment":
        inputs["number"] = i.get("number", "integer", 1, tuple(EXPERIMENTS))
        inputs["omega"] = i.get("omega", "number", DEFAULT_OMEGA, positive=True, unit="rad/s")
    else:
        if ("voltage" in table) == ("file" in table):
            raise i.error("voltage", "or input.file: give exactly one of them for kind = 'voltage'")
        if "voltage" in table:
            v = table["voltage"]
            if not (type(v) is list and len(v) == 6 and all(type(x) in (int, float) and math.isfinite(x) for x in v)):
                raise i.error("voltage", f"must be an array of 6 finite numbers (V), got {v!r}")
            inputs["voltage"] = [float(x) for x in v]
        else:
            inputs["file"] = here / i.get("file", "string", None)

    c = Section(path, "controller", data.get("controller", {}), ("kp", "kd", "voltage_limit"))
    if kind != "experiment" and c.table:
        raise c.error(next(iter(c.table)), "applies only to input kind = 'experiment' (a leg loop tracks its reference)")
    gains = {}
    for key in ("kp", "kd", "voltage_limit"):
        gains[key] = c.get(key, "number", getattr(LegLoop, key))
        if gains[key] < 0 or (key == "voltage_limit" and gains[key] == 0):
            raise c.error(key, f"must be {'> 0' if key == 'voltage_limit' else '>= 0'}, got {gains[key]!r}")
    leg_loop = LegLoop(**gains)

    r = Section(path, "run", data.get("run", {}), ("dt", "duration", "record_every"))
    dt = r.get("dt", "number", 1e-5, positive=True, unit="s")
    duration = r.get("duration", "number", None, positive=True, unit="s")
    record_every = r.get("record_every", "integer", default_record_every(dt), positive=True)
    if duration is not None and duration < dt:
        raise r.error("duration", f"= {duration:g} s is shorter than one step (run.dt = {dt:g} s)")

    o = Section(path, "output", data.get("output", {}), ("dir", "csv", "npz", "plot"))
    out = o.get("dir", "string", None)
    outputs = {k: o.get(k, "boolean", True) for k in ("csv", "npz", "plot")}
    return Config(path, model, params, inputs, leg_loop, dt, duration, record_every,
                  Path("results") if out is None else here / out, outputs)


def _label(model):
    """The simulation's name: Sim-A, Sim-B or exact when it is one of the paper's runs."""
    names = {v: k for k, v in SIMULATIONS.items()}
    return names.get((model.jacobian_variant, model.angular_velocity),
                     f"{model.jacobian_variant}-{model.angular_velocity}")


def run_simulation(args):
    """Run the TOML-described simulation; write its series, figure and parameters."""
    config = load_config(args.config)
    out = Path(args.out) if args.out else config.out
    model = Model(config.model["jacobian"], config.model["angular_velocity"], config.model["legs"], config.params)
    machine = Machine(model, config.model["electrical"], config.leg_loop)
    check_step(machine, config.dt, f"{config.path}: run.dt")
    inp = config.input
    voltages = None
    if inp["kind"] == "voltage" and "file" in inp:
        voltages = _read(results.read_voltage_csv, inp["file"], f"{config.path}: input.file")
    duration = config.duration or (len(voltages) * config.dt if voltages is not None else DURATION_S)
    n_steps = int(round(duration / config.dt))
    if voltages is not None and n_steps > len(voltages):
        raise UsageError(f"{config.path}: run.duration = {duration:g} s needs {n_steps} steps, "
                         f"input.file has {len(voltages)}")
    label = _label(model)
    home = model.leg_lengths(config.params.home_pose)
    stem = config.path.stem
    written = [out / f"{stem}.params.json"]
    results.write_json(written[0], results.parameters_record(
        config.params, command="simulate", config=str(config.path), model=config.model, label=label,
        input={**inp, "omega_note": OMEGA_NOTE} if inp["kind"] == "experiment" else inp,
        leg_loop=leg_loop_record(config.leg_loop) if inp["kind"] == "experiment" else None,
        dt_s=config.dt, duration_s=duration, n_steps=n_steps, record_every=config.record_every,
        lengths_compared=LENGTHS["integrated"]))

    start = time.perf_counter()
    reference = None
    if inp["kind"] == "experiment":
        trajectory = EXPERIMENTS[inp["number"]]
        t_steps = np.arange(n_steps) * config.dt
        result = machine.track(reference_lengths(model, trajectory, t_steps, inp["omega"]), config.dt,
                               record_every=config.record_every)
        reference = result.reference
        title = f"{trajectory.name}, omega = {inp['omega']:.6g} rad/s, {label}"
    else:
        if voltages is None:
            voltages = np.tile(inp["voltage"], (n_steps, 1))
        result = machine.simulate(voltages[:n_steps], config.dt, record_every=config.record_every)
        title = f"{config.path.name}: voltage input, {label}"
    print(f"simulated {duration:g} s ({n_steps} steps of {config.dt:g} s, {label}, "
          f"electrical = {config.model['electrical']}) in {time.perf_counter() - start:.1f} s", file=sys.stderr)

    lengths = result.leg_lengths_integrated
    if config.outputs["csv"]:
        results.write_series_csv(out / f"{stem}.csv", result.t, {label: result}, reference)
        written.append(out / f"{stem}.csv")
    if config.outputs["npz"]:
        results.write_series_npz(out / f"{stem}.npz", result.t, {label: result}, reference,
                                 dt=config.dt, home=home)
        written.append(out / f"{stem}.npz")
    if config.outputs["plot"]:
        series = {"reference": (result.t, reference)} if reference is not None else {}
        series[label] = (result.t, lengths)
        plots.plot_legs(out / f"{stem}.png", title, home, series)
        written.append(out / f"{stem}.png")
    if reference is not None:
        print(f"E ({label} vs reference, leg lengths integrated) = {cost(lengths, reference):.4f} mm")
    final = 1e3 * (lengths[-1] - home)
    print("final leg lengths about home (mm): " + " ".join(f"{v:.3f}" for v in final))
    _wrote(written)
    return 0


# -- derive -----------------------------------------------------------------------------
def run_derive(command, rest):
    """``python -m derive [--check] rest...`` in a subprocess; its exit code.  After a
    successful derivation, drop numba's cached machine code (as ``make derive``)."""
    code = subprocess.call([sys.executable, "-m", "derive", *PASSTHROUGH[command], *rest])
    if code == 0 and command == "derive" and not {"-h", "--help"} & set(rest):
        for folder in ("generated", "stewart_sim"):
            for cached in (ROOT / folder).rglob("*.nb[ic]"):
                cached.unlink(missing_ok=True)
    return code


# -- main -------------------------------------------------------------------------------
def build_parser():
    parser = argparse.ArgumentParser(prog="stewart-sim", description=__doc__.split("\n")[0],
                                     epilog="Exit codes: 0 success, 2 bad input, 1 failure while running.")
    parser.add_argument("--traceback", action="store_true", help="show the traceback of a failure")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    e = sub.add_parser("experiments", help="run the paper's experiments (Sim-A, Sim-B, exact)",
                       description="Run the paper's experiments [67]-[69] and write, into --out, per experiment "
                                   "experiment_N.csv/.npz/.png, and cost.csv and params.json; print the cost "
                                   f"table like the paper's Table 5.  {OMEGA_NOTE}.")
    e.add_argument("which", nargs="*", default=["all"], type=_experiment_argument, metavar="{1,2,3,all}",
                   help="experiments to run (default all)")
    e.add_argument("--out", default="results", help="output folder (default results)")
    e.add_argument("--omega", type=_omega_argument, default=DEFAULT_OMEGA,
                   help="frequency w in rad/s, a number or 'pi' (default pi)")
    e.add_argument("--dt", type=float, default=1e-5, help="RK4 step in s (default 1e-5; < ~1.04e-4 for dynamic)")
    e.add_argument("--electrical", choices=ELECTRICAL, default="dynamic",
                   help="motor current as a state (dynamic) or neglecting the inductance (static)")
    e.add_argument("--legs", choices=LEG_MODELS, default="lumped", help="leg mass model (default lumped)")
    e.add_argument("--measured", type=_measured_argument, action="append", default=[], metavar="N=FILE",
                   help="measured leg lengths of experiment N: CSV with a header, time (s) and six legs (mm)")
    e.add_argument("--lengths", choices=LENGTHS, default="integrated",
                   help="leg lengths compared and plotted: integrated from ldd [66] (default, the paper's "
                        "Figure 9; the leg loop feeds these back) or from the pose X by [6]")
    e.add_argument("--record-every", type=_positive_int, default=None, metavar="K",
                   help="record every K steps (default: about every 1 ms)")
    e.set_defaults(run=run_experiments)

    s = sub.add_parser("simulate", help="run a simulation described by a TOML file",
                       description="Run the simulation a TOML file describes (see examples/simulate.toml); "
                                   "write <stem>.csv/.npz/.png and <stem>.params.json.")
    s.add_argument("config", type=Path, help="TOML file")
    s.add_argument("--out", default=None, help="output folder (default [output] dir, else results)")
    s.set_defaults(run=run_simulation)

    sub.add_parser("derive", help="re-derive generated/ (python -m derive; about a minute)", add_help=False)
    sub.add_parser("check-generated", help="compare generated/ with a fresh derivation (python -m derive --check)",
                   add_help=False)
    return parser


def main(argv=None):
    """The stewart-sim command; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    first = next((k for k, a in enumerate(argv) if not a.startswith("-")), None)
    if first is not None and argv[first] in PASSTHROUGH:
        return run_derive(argv[first], argv[first + 1:])
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:          # --help (0) or a usage error (2), already printed
        return e.code if isinstance(e.code, int) else 0 if e.code is None else 2
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return args.run(args)
    except UsageError as e:
        print(f"stewart-sim {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"stewart-sim {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as e:
        if args.traceback:
            raise
        print(f"stewart-sim {args.command}: failed: {type(e).__name__}: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
