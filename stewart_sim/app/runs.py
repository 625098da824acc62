"""Running the paper's experiments and TOML-described simulations, with their files: the
Python API behind ``stewart-sim experiments`` and ``stewart-sim simulate``.

    from stewart_sim.app import runs
    outcome = runs.run_experiments([1, 2, 3], out="results")     # files, runs and the cost rows
    print(runs.experiments_table(outcome))
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.metrics import cost, cost_table, format_cost_table, tracking_rows, tracking_table
from ..core.checks import positive_step
from ..core.errors import ArgumentError, SimulationError
from ..io.files import RunFolder, parameters_record, write_json
from ..io.series import RunSeries, params_metadata, write_cost_csv, write_series, write_tracking_csv
from ..machine import references
from ..machine.controllers import CONTROLLERS, LegLoop, controller_of
from ..machine.machine import MAX_STEPS, Machine, RunOptions, SimulationResult
from ..model.model import Model
from ..presets import paper
from ..viz.plots import DEFAULT_DPI, check_dpi, check_formats, write_figures
from .config import Config, default_record_every

__all__ = [
    "LENGTH_SOURCES",
    "ExperimentRun",
    "ExperimentsOutcome",
    "SimulationOutcome",
    "run_experiment",
    "run_experiments",
    "run_config",
    "experiments_table",
    "tracking_table",
    "events_summary",
    "simulation_name",
    "run_name",
    "reference_lengths",
    "experiment_trajectory",
]

LENGTH_SOURCES = {"integrated": "leg_lengths_integrated", "pose": "leg_lengths"}
"""Leg lengths to compare and plot: integrated from ldd = J Xdd + Jdot Xd [66] (the paper's
Figure 9, and what the leg loop feeds back), or from the pose X by [6]."""


def experiment_trajectory(model: Model, number: int, omega: float) -> Any:
    """The paper's trajectory ``number`` at w = omega about the model's own home pose."""
    return paper.experiment(number, omega, model.params.home_pose)


def reference_lengths(model: Model, number: int, t: np.ndarray, omega: float) -> np.ndarray:
    """Leg lengths of the paper's trajectory ``number`` by inverse kinematics [6], saturated to
    +-stroke about the home lengths (Figure 10; references.reference_rows)."""
    return references.reference_rows(model, experiment_trajectory(model, number, omega), t, width=6)


def events_summary(label, events) -> list:
    """Lines that say what happened on the way (``SimulationResult.events``), if anything."""
    lines = []
    if events.get("end_stop"):
        legs = ", ".join(
            f"leg {leg} from {e['first_t_s']:.3g} s for {e['steps']} steps"
            for leg, e in events["end_stop"].items()
        )
        lines.append(f"{label}: at its end stop: {legs}")
    if events.get("voltage_saturated"):
        legs = ", ".join(
            f"leg {leg} {100 * f:.1f} %" for leg, f in events["voltage_saturated"].items()
        )
        lines.append(f"{label}: voltage at the limit for {legs} of the steps")
    if events.get("reference_clipped"):
        legs = ", ".join(
            f"leg {leg} {100 * f:.1f} %" for leg, f in events["reference_clipped"].items()
        )
        lines.append(f"{label}: reference clipped to the stroke for {legs} of the steps")
    return lines


def simulation_name(model) -> str:
    """The paper's name of a model form (Sim-A, Sim-B, exact), else jacobian-map."""
    names = {v: k for k, v in paper.SIMULATIONS.items()}
    return names.get(
        (model.jacobian_variant, model.angular_velocity),
        f"{model.jacobian_variant}-{model.angular_velocity}",
    )


@dataclass
class ExperimentRun:
    number: int
    omega: float
    t: np.ndarray
    reference: np.ndarray
    results: dict  # simulation name -> SimulationResult


def run_name(simulation, controller=None) -> str:
    """The name of a run in files and tables: the simulation's, then the controller's if it is
    not the default leg loop (e.g. Sim-A-computed-torque)."""
    return simulation if controller in (None, "leg-loop") else f"{simulation}-{controller}"


def run_experiment(
    number: int,
    omega: float = paper.DEFAULT_OMEGA,
    dt: float = 1e-5,
    electrical: str = "dynamic",
    record_every: int | None = None,
    params: Any = None,
    legs: str = "lumped",
    simulations: dict[str, tuple[str, str]] = paper.SIMULATIONS,
    progress: Any = None,
    controllers: Any = ("leg-loop",),
) -> ExperimentRun:
    """Run one of the paper's experiments for each simulation {name: (jacobian, map)} and each
    controller (names of controllers.CONTROLLERS, or gains objects), all tracking the same
    saturated reference; results by ``run_name``; records about every 1 ms by default;
    ``params`` default the paper's."""
    if number not in paper.EXPERIMENTS:
        raise ArgumentError(
            "number",
            f"unknown experiment {number!r}; allowed: {', '.join(map(str, paper.EXPERIMENTS))}",
        )
    if not (isinstance(omega, (int, float)) and math.isfinite(omega) and omega > 0):
        raise ArgumentError("omega", f"omega must be a positive number of rad/s, got {omega!r}")
    params = paper.params() if params is None else params
    dt = positive_step(dt)
    n_steps = int(round(paper.DURATION_S / dt))
    options = RunOptions(
        record_every=default_record_every(dt) if record_every is None else record_every,
        progress=progress,
    )
    results: dict[str, SimulationResult] = {}
    for simulation, (jacobian, angular_velocity) in simulations.items():
        model = Model(jacobian, angular_velocity, legs, params=params)
        trajectory = experiment_trajectory(
            model, number, omega
        )  # every form has the same leg lengths [6]
        machine = Machine(model, electrical=electrical)
        for controller in controllers:
            name = run_name(simulation, _controller_name(controller))
            try:
                results[name] = machine.track(trajectory, dt, controller, n_steps, options=options)
            except SimulationError as e:
                e.run = ExperimentRun(
                    number,
                    omega,
                    e.result.t,
                    e.result.reference,  # type: ignore[attr-defined]
                    {**results, name: e.result},
                )
                raise
    first = next(iter(results.values()))
    return ExperimentRun(number, omega, first.t, first.reference, results)


def _controller_name(controller: Any) -> str | None:
    """The name of a controller given by name, gains object or user controller."""
    if controller is None or isinstance(controller, str):
        return controller
    if hasattr(controller, "function"):
        return controller.name
    return controller_of(controller).name


@dataclass
class ExperimentsOutcome:
    runs: list
    rows: list  # cost_table rows
    written: list  # paths
    settings: dict = field(default_factory=dict)
    tracking: list = field(default_factory=list)  # tracking_rows


def run_experiments(
    numbers: Any,
    out: Any = "results",
    omega: float = paper.DEFAULT_OMEGA,
    dt: float = 1e-5,
    electrical: str = "dynamic",
    legs: str = "lumped",
    measured: dict[int, Any] | None = None,
    lengths: str = "integrated",
    record_every: int | None = None,
    controllers: Any = (),
    log: Any = None,
    figure_formats: Any = ("png",),
    dpi: float = DEFAULT_DPI,
) -> ExperimentsOutcome:
    """Run the paper's experiments ``numbers`` and write, into ``out``, per experiment
    experiment_N.csv/.npz, its figures (viz.plots.write_figures: experiment_N.<format> the leg
    lengths, experiment_N_pose, _voltage, _current, in each of ``figure_formats``, PNG at
    ``dpi``), and cost.csv, tracking.csv, events.json and params.json.
    ``measured``: {experiment: (t s, lengths m)}.  ``controllers``: names of controllers run
    besides the default leg loop (each simulation once per controller; the cost table and
    tracking.csv gain their rows).  ``log``: a function of one line, told of each experiment's
    progress."""
    log = log or (lambda line: None)
    figure_formats = check_formats(figure_formats, "figure_format")
    dpi = check_dpi(dpi)
    params = paper.params()
    model = Model(params=params, legs=legs)
    Machine(model, electrical).check_step(dt)
    if paper.DURATION_S / dt > MAX_STEPS:
        raise ArgumentError(
            "dt",
            f"dt = {dt:g} s makes {paper.DURATION_S / dt:.3g} steps, more than {MAX_STEPS:.0e}",
        )
    for name in controllers:
        if name not in CONTROLLERS or CONTROLLERS[name].gains is None:
            raise ArgumentError(
                "controller",
                f"unknown controller {name!r}; allowed: "
                f"{', '.join(c for c in CONTROLLERS if CONTROLLERS[c].gains is not None)}",
            )
    controllers = ("leg-loop", *(c for c in dict.fromkeys(controllers) if c != "leg-loop"))
    record_every = record_every or default_record_every(dt)
    field_name = LENGTH_SOURCES[lengths]
    home = model.leg_lengths(params.home_pose)
    measured = measured or {}
    folder = RunFolder(out)
    gains = {c: CONTROLLERS[c].gains() for c in controllers}  # type: ignore[misc]
    settings: dict[str, Any] = dict(
        command="experiments",
        experiments=list(numbers),
        omega_rad_s=omega,
        omega_note=paper.OMEGA_NOTE,
        dt_s=dt,
        duration_s=paper.DURATION_S,
        record_every=record_every,
        electrical=electrical,
        legs=legs,
        simulations={
            k: {"jacobian": j, "angular_velocity": w} for k, (j, w) in paper.SIMULATIONS.items()
        },
        leg_loop=LegLoop().to_dict(),
        lengths=lengths,
        lengths_compared=field_name,
        controllers={c: g.to_dict() for c, g in gains.items()},
    )

    def series_of(run: ExperimentRun) -> RunSeries:
        name = paper.EXPERIMENTS[run.number].name
        return RunSeries(
            run.t,
            dict(run.results),
            run.reference,
            f"{name}, omega = {run.omega:.6g} rad/s; leg lengths {lengths}",
            home,
            field_name,
            measured={"measured": measured[run.number]} if run.number in measured else {},
            metadata=dict(
                experiment=run.number, omega=run.omega, dt=dt, home=home, **params_metadata(params)
            ),
        )

    def write(run: ExperimentRun) -> None:
        series = series_of(run)
        write_series(folder, f"experiment_{run.number}", series)
        write_figures(folder, f"experiment_{run.number}", series, figure_formats, dpi)

    runs = []
    with folder:
        write_json(folder.path("params.json"), parameters_record(params, **settings))
        for n in numbers:
            log(
                f"experiment {n} ({paper.EXPERIMENTS[n].name}): {', '.join(paper.SIMULATIONS)}, dt "
                f"= {dt:g} s, "
                f"electrical = {electrical} ..."
            )
            start = time.perf_counter()
            try:
                run = run_experiment(
                    n,
                    omega=omega,
                    dt=dt,
                    electrical=electrical,
                    record_every=record_every,
                    params=params,
                    legs=legs,
                    controllers=controllers,
                )
            except SimulationError as e:  # keep what was computed, in the partial folder
                write(e.run)  # type: ignore[attr-defined]
                raise
            write(run)
            log(f"experiment {n}: done in {time.perf_counter() - start:.1f} s")
            runs.append(run)
        rows = []
        for controller in controllers:
            rows += cost_table(
                runs,
                lengths=field_name,
                measured=measured,
                simulations=[run_name(s, controller) for s in paper.COMPARED],
            )
        rows.sort(key=lambda row: row[0])
        write_cost_csv(folder.path("cost.csv"), rows)
        tracking = tracking_rows(runs, field_name)
        write_tracking_csv(folder.path("tracking.csv"), tracking)
        settings["events"] = {
            run.number: {k: r.events for k, r in run.results.items()} for run in runs
        }
        write_json(folder.path("events.json"), settings["events"])
    return ExperimentsOutcome(
        runs, rows, [folder.final(n) for n in folder.names], settings, tracking
    )


def experiments_table(outcome: ExperimentsOutcome) -> str:
    """The cost table of ``run_experiments`` laid out like the paper's Table 5."""
    s = outcome.settings
    return format_cost_table(
        outcome.rows,
        {run.number: paper.EXPERIMENTS[run.number].name for run in outcome.runs},
        title=f"Cost E [70] in mm, leg lengths {s['lengths']}; "
        f"omega = {s['omega_rad_s']:.6g} rad/s, dt = {s['dt_s']:g} s, electrical = "
        f"{s['electrical']}, "
        f"legs = {s['legs']}",
        reference_columns=paper.table5_columns(),
    )


@dataclass
class SimulationOutcome:
    result: SimulationResult
    name: str
    written: list[Path]
    elapsed_s: float
    cost_mm: float | None  # E against the reference (tracking runs)
    final_lengths_mm: np.ndarray  # integrated leg lengths about home at the end


def run_config(
    config: Config, out: Any = None, figure_formats: Any = None, dpi: Any = None
) -> SimulationOutcome:
    """Run the simulation a ``config.Config`` describes; write its series, figures and parameters
    into ``out`` (default the config's output folder).  ``figure_formats`` and ``dpi``: those of
    the figures (viz.plots.write_figures), default the config's ([output] figure_formats, dpi)."""
    figure_formats = check_formats(
        config.figure_formats if figure_formats is None else figure_formats, "figure_format"
    )
    dpi = check_dpi(config.dpi if dpi is None else dpi)
    folder = RunFolder(out if out is not None else config.out)
    machine = config.machine
    model, params = machine.model, machine.model.params
    inp = config.input
    n_steps = config.n_steps
    name = simulation_name(model)
    home = model.leg_lengths(params.home_pose)
    stem = config.path.stem
    tracking = config.trajectory is not None
    controller = config.controller
    if tracking:
        name = run_name(name, _controller_name(controller))
    options = RunOptions(record_every=config.record_every)
    formats = [fmt for fmt, wanted in config.outputs.items() if wanted and fmt != "png"]
    figures = config.outputs.get("png", True)

    def write(result: SimulationResult, title: str) -> None:
        series = RunSeries(
            result.t,
            {name: result},
            result.reference,
            title,
            home,
            metadata=dict(dt=config.dt, home=home, **params_metadata(params)),
        )
        write_series(folder, stem, series, formats)
        if figures:
            write_figures(folder, stem, series, figure_formats, dpi)

    start = time.perf_counter()
    with folder:
        write_json(
            folder.path(f"{stem}.params.json"),
            parameters_record(
                params,
                command="simulate",
                config=str(config.path),
                model=config.model,
                label=name,
                input={
                    **{
                        k: (str(v) if isinstance(v, Path) else v)
                        for k, v in inp.items()
                        if k != "voltages"
                    },
                    **({"omega_note": paper.OMEGA_NOTE} if inp["kind"] == "experiment" else {}),
                    **(
                        {"trajectory": repr(config.trajectory)}
                        if inp["kind"] == "trajectory"
                        else {}
                    ),
                },
                controller={"kind": _controller_name(controller), **controller.to_dict()}
                if tracking
                else None,
                dt_s=config.dt,
                duration_s=n_steps * config.dt,
                n_steps=n_steps,
                record_every=config.record_every,
                lengths_compared=LENGTH_SOURCES["integrated"],
            ),
        )
        if tracking:
            trajectory = config.trajectory
            title = (
                f"{trajectory.name}"
                + (f", omega = {inp['omega']:.6g} rad/s" if inp["kind"] == "experiment" else "")
                + f", {name}"
            )
            run = partial(
                machine.track, trajectory, config.dt, controller, n_steps, options=options
            )
        else:
            title = f"{config.path.name}: voltage input, {name}"
            voltages = inp["voltages"]
            run = partial(
                machine.simulate,
                voltages if callable(voltages) else voltages[:n_steps],
                config.dt,
                n_steps,
                options=options,
            )
        try:
            result = run()
        except SimulationError as e:  # keep what was computed, in the partial folder
            write(e.result, title)
            raise
        elapsed = time.perf_counter() - start
        write(result, title)
        write_json(folder.path(f"{stem}.events.json"), result.events)
    lengths = result.leg_lengths_integrated
    written = [folder.final(n) for n in folder.names]
    return SimulationOutcome(
        result,
        name,
        written,
        elapsed,
        cost(lengths, result.reference) if tracking else None,
        1e3 * (lengths[-1] - home),
    )
