"""Many simulations at once, on all cores: ``simulate_many`` and ``track_many``.

Each run is the very call ``Machine.simulate`` (or ``track``) would make, so each result equals
the one-by-one result to the bit; the runs go to a pool of threads, and the compiled loops
release the GIL (``loop``), so that the threads run on all cores.  The machines may differ
in every Params field and option::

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
from .machine import (
    ControllerArgument,
    Machine,
    RunOptions,
    SimulationResult,
    Start,
    record_files,
)
from .progress import progress_bar

__all__ = ["ERRORS", "simulate_many", "track_many", "run_many", "workers_for"]

ERRORS = ("raise", "keep")
"""What a run that stops does, "raise" its SimulationError (after the other runs finish) or "keep"
it in the results list in the run's place."""


def _jobs(
    machines: Machine | Sequence[Machine], inputs: Any, what: str
) -> list[tuple[Machine, Any]]:
    """[(machine, input)]: one machine for every input, one input for every machine, or as
    many of each (a list or tuple is many; anything else one)."""
    many_inputs = isinstance(inputs, (list, tuple))
    machine_list: list[Any] = list(machines) if isinstance(machines, (list, tuple)) else [machines]
    inputs = list(inputs) if many_inputs else [inputs]
    if not machine_list or not inputs:
        raise ArgumentError("machines", f"machines and {what} must not be empty")
    for k, machine in enumerate(machine_list):
        if not isinstance(machine, Machine):
            raise ArgumentError(
                f"machines[{k}]", f"machines[{k}] must be a Machine, got {type(machine).__name__}"
            )
    if len(machine_list) == 1:
        machine_list = machine_list * len(inputs)
    if len(inputs) == 1:
        inputs = inputs * len(machine_list)
    if len(machine_list) != len(inputs):
        raise ArgumentError(
            what,
            f"{len(machine_list)} machines for {len(inputs)} {what}: give one of them, or as "
            "many of each",
        )
    return list(zip(machine_list, inputs, strict=True))


def workers_for(workers: int | None, n_runs: int) -> int:
    """The threads to use for a batch.

    Parameters
    ----------
    workers : int or None
        A whole number >= 1, or None: the cores this process may use.
    n_runs : int
        The runs; never more threads than runs.

    Returns
    -------
    int
        At least 1.

    Raises
    ------
    ArgumentError
        Naming ``workers``, if it is not an integer >= 1.
    """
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
    """The results of calls in a pool of threads, in the calls' order.

    A call's SimulationError is kept in its place, then raised (``errors="raise"``) after all
    have run.

    Parameters
    ----------
    calls : sequence of callable
        Functions of no argument.
    workers : int, optional
        Threads (``workers_for``; default every core this process may use).
    errors : {"raise", "keep"}
        What a call that raises SimulationError does (``ERRORS``).
    progress : bool or str, optional
        A bar that counts runs (False or None: none).

    Returns
    -------
    list
        The calls' results; with ``errors="keep"``, a SimulationError in place of each run
        that stopped.

    Raises
    ------
    ArgumentError
        For an unknown ``errors`` or a bad ``workers``.
    core.errors.SimulationError
        With ``errors="raise"``, the first (in order) run that stopped: its message prefixed
        with ``"run <k>: "``, its result, status and step kept.
    """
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


def _quiet(options: RunOptions | None, n_runs: int) -> list[RunOptions]:
    """Each run's options, without its own progress bar (the batch's bar counts runs), and
    with ``records_to``, its own files: run k's prefix is ``<records_to>-<k>``.  Files of those
    prefixes that exist are refused before any run starts (unless ``overwrite_records``)."""
    if options is None:
        return [RunOptions(progress=False)] * n_runs
    if not isinstance(options, RunOptions):
        raise ArgumentError(
            "options", f"options must be a RunOptions, got {type(options).__name__}"
        )
    quiet = RunOptions(**{**vars(options), "progress": False})
    if options.records_to is None:
        return [quiet] * n_runs
    prefix = os.fspath(options.records_to)
    each = [RunOptions(**{**vars(quiet), "records_to": f"{prefix}-{k}"}) for k in range(n_runs)]
    if not options.overwrite_records:
        for k, run in enumerate(each):
            assert run.records_to is not None
            for path in record_files(run.records_to):
                if os.path.lexists(path):
                    raise ArgumentError(
                        "records_to",
                        f"records_to: {path} exists (run k of a batch records to "
                        f"'<records_to>-<k>', run {k} to {prefix}-{k}); give another "
                        "records_to, remove it, or allow it to be replaced "
                        "(RunOptions(overwrite_records=True))",
                    )
    return each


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
        The machines (a list or tuple; one machine is shared by all runs).
    inputs : voltage input or list of them
        An array of shape (n, 6) or a function of t (see ``Machine.simulate``); one input is
        shared by all runs.
    dt, n_steps, start, options
        As in ``Machine.simulate`` (shared), except ``options.records_to``: each run has files
        of its own, run k's of the prefix ``<records_to>-<k>``
        (``<records_to>-<k>.records.npy`` and ``.voltages.npy``).
    workers : int, optional
        Threads (default every core this process may use).
    errors : {"raise", "keep"}
        A run that stops: raise its SimulationError (after the others finish), or keep it in
        the results in the run's place.
    progress : bool or str, optional
        A bar that counts runs.

    Returns
    -------
    list of SimulationResult or core.errors.SimulationError
        One per run, in order (a SimulationError only with ``errors="keep"``).

    Raises
    ------
    ArgumentError
        For bad input, naming it (no machines or inputs, a machine that is not a Machine,
        numbers of machines and inputs that do not match, bad options, records files that
        exist), before any run starts.
    core.errors.SimulationError
        With ``errors="raise"``, for the first run that stopped (``run_many``).
    """
    jobs = _jobs(machines, inputs, "inputs")
    each = _quiet(options, len(jobs))
    calls = [
        lambda m=m, i=i, o=o: m.simulate(i, dt, n_steps, start, o)
        for (m, i), o in zip(jobs, each, strict=True)
    ]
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
    """``[machine.track(reference, dt, controller, n_steps, start, options)]`` for each pair,
    as ``simulate_many``.

    Parameters
    ----------
    machines : Machine or list of Machine
        The machines (a list or tuple; one machine is shared by all runs).
    references : trajectory, array_like or callable, or a list of them
        Trajectories, lengths or rows (see ``Machine.track``); one is shared by all runs.
    dt : float
        The step, s.
    controller : controller or list of them, optional
        As in ``Machine.track``, shared; a list gives one per run.
    n_steps, start, options
        As in ``Machine.track`` (shared; with ``options.records_to``, run k's files are
        ``<records_to>-<k>.records.npy`` and ``.voltages.npy``, as in ``simulate_many``).
    workers : int, optional
        Threads (default every core this process may use).
    errors : {"raise", "keep"}
        As in ``simulate_many``.
    progress : bool or str, optional
        A bar that counts runs.

    Returns
    -------
    list of SimulationResult or core.errors.SimulationError
        One per run, in order (a SimulationError only with ``errors="keep"``).

    Raises
    ------
    ArgumentError
        For bad input, naming it (as ``simulate_many``; a list of controllers of another
        length than the runs).
    core.errors.SimulationError
        With ``errors="raise"``, for the first run that stopped (``run_many``).
    """
    jobs = _jobs(machines, references, "references")
    controllers = controller if isinstance(controller, list) else [controller] * len(jobs)
    if len(controllers) != len(jobs):
        raise ArgumentError("controller", f"{len(controllers)} controllers for {len(jobs)} runs")
    each = _quiet(options, len(jobs))
    calls = [
        lambda m=m, r=r, c=c, o=o: m.track(r, dt, c, n_steps, start, o)
        for (m, r), c, o in zip(jobs, controllers, each, strict=True)
    ]
    return run_many(calls, workers, errors, progress)
