"""Many simulations at once, on all cores: ``simulate_many`` and ``track_many``.

Each run is the very call ``Machine.simulate`` (or ``track``) would make, so each result equals
the one-by-one result to the bit; the runs go to a pool of threads, and the compiled loops
release the GIL (machine_core), so that the threads run on all cores.  The machines may differ
in every Params field and option.

    from stewart_sim import Machine, Model, simulate_many
    results = simulate_many([Machine(Model(params=p)) for p in variants], voltages, 1e-5)
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Any, Literal

from ..core.checks import count
from ..core.errors import ArgumentError, SimulationError
from .machine import ControllerArgument, Machine, RunOptions, SimulationResult, Start
from .progress import progress_bar

__all__ = ["ERRORS", "simulate_many", "track_many", "run_many", "workers_for"]

ERRORS = ("raise", "keep")
"""What a run that stops does: raise its SimulationError (after the other runs finish), or keep
it in the results list in the run's place."""


def _jobs(
    machines: Machine | Sequence[Machine], inputs: Any, what: str
) -> list[tuple[Machine, Any]]:
    """[(machine, input)]: one machine for every input, or one input for every machine, or as many of each."""
    many_machines = isinstance(machines, (list, tuple))
    many_inputs = isinstance(inputs, (list, tuple))
    machines = list(machines) if many_machines else [machines]
    inputs = list(inputs) if many_inputs else [inputs]
    if not machines or not inputs:
        raise ArgumentError("machines", f"machines and {what} must not be empty")
    for k, machine in enumerate(machines):
        if not isinstance(machine, Machine):
            raise ArgumentError(
                f"machines[{k}]", f"machines[{k}] must be a Machine, got {type(machine).__name__}"
            )
    if len(machines) == 1:
        machines = machines * len(inputs)
    if len(inputs) == 1:
        inputs = inputs * len(machines)
    if len(machines) != len(inputs):
        raise ArgumentError(
            what,
            f"{len(machines)} machines for {len(inputs)} {what}: give one of them, or as many "
            "of each",
        )
    return list(zip(machines, inputs, strict=True))


def workers_for(workers: int | None, n_runs: int) -> int:
    """Threads to use: ``workers`` (a whole number >= 1), else the cores this process may use."""
    if workers is None:
        cores = (
            len(os.sched_getaffinity(0))
            if hasattr(os, "sched_getaffinity")
            else os.cpu_count() or 1
        )
        return max(1, min(cores, n_runs))
    return max(1, min(count(workers, "workers", minimum=1), n_runs))


def run_many(
    calls: Sequence[Callable[[], Any]],
    workers: int | None = None,
    errors: Literal["raise", "keep"] = "raise",
    progress: bool | str | None = None,
) -> list[Any]:
    """The results of calls (functions of no argument) in the pool, in their order; a call's
    SimulationError is kept in its place, then raised (errors="raise") after all have run."""
    if errors not in ERRORS:
        raise ArgumentError("errors", f"errors must be one of {', '.join(ERRORS)}, got {errors!r}")
    results: list[Any] = [None] * len(calls)
    bar = progress_bar(len(calls), progress or False, "runs", unit="run")
    with ThreadPoolExecutor(workers_for(workers, len(calls))) as pool:
        futures = {pool.submit(call): k for k, call in enumerate(calls)}
        for future in as_completed(futures):
            k = futures[future]
            try:
                results[k] = future.result()
            except SimulationError as e:
                results[k] = e
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    if errors == "raise":
        for k, result in enumerate(results):
            if isinstance(result, SimulationError):
                raise SimulationError(
                    f"run {k}: {result}", result.result, result.status, result.step
                ) from result
    return results


def _quiet(options: RunOptions | None) -> RunOptions:
    """The runs' options without their own progress bars (the batch's bar counts runs)."""
    if options is None:
        return RunOptions(progress=False)
    if not isinstance(options, RunOptions):
        raise ArgumentError(
            "options", f"options must be a RunOptions, got {type(options).__name__}"
        )
    return RunOptions(**{**vars(options), "progress": False})


def simulate_many(
    machines: Machine | Sequence[Machine],
    inputs: Any,
    dt: float,
    n_steps: int | None = None,
    start: Start | None = None,
    options: RunOptions | None = None,
    workers: int | None = None,
    errors: Literal["raise", "keep"] = "raise",
    progress: bool | str | None = None,
) -> list[SimulationResult | SimulationError]:
    """``[machine.simulate(input, dt, n_steps, start, options)]`` for each pair, on ``workers``
    threads (default: every core); each result equals the one-by-one call's to the bit.

    Parameters
    ----------
    machines : Machine or list of Machine
    inputs : voltage input or list of them
        An (n_steps, 6) array or a function of t (see ``Machine.simulate``); one machine or one
        input is shared by all runs.
    dt, n_steps, start, options
        As in ``Machine.simulate`` (shared).
    workers : int, optional
        Threads (default every core this process may use).
    errors : {"raise", "keep"}
        A run that stops: raise its SimulationError (after the others finish), or keep it in
        the results in the run's place.
    progress : bool or str, optional
        A bar that counts runs.
    """
    jobs = _jobs(machines, inputs, "inputs")
    quiet = _quiet(options)
    calls = [lambda m=m, i=i: m.simulate(i, dt, n_steps, start, quiet) for m, i in jobs]
    return run_many(calls, workers, errors, progress)


def track_many(
    machines: Machine | Sequence[Machine],
    references: Any,
    dt: float,
    controller: ControllerArgument | list[ControllerArgument] = None,
    n_steps: int | None = None,
    start: Start | None = None,
    options: RunOptions | None = None,
    workers: int | None = None,
    errors: Literal["raise", "keep"] = "raise",
    progress: bool | str | None = None,
) -> list[SimulationResult | SimulationError]:
    """``[machine.track(reference, dt, controller, n_steps, start, options)]`` for each pair
    (references: trajectories, lengths or rows; see ``Machine.track``), as ``simulate_many``.
    ``controller`` is shared; a list gives one per run."""
    jobs = _jobs(machines, references, "references")
    controllers = controller if isinstance(controller, list) else [controller] * len(jobs)
    if len(controllers) != len(jobs):
        raise ArgumentError("controller", f"{len(controllers)} controllers for {len(jobs)} runs")
    quiet = _quiet(options)
    calls = [
        lambda m=m, r=r, c=c: m.track(r, dt, c, n_steps, start, quiet)
        for (m, r), c in zip(jobs, controllers, strict=True)
    ]
    return run_many(calls, workers, errors, progress)
