"""Many simulations at once, on all cores: ``simulate_many`` and ``track_many``.

Each run is the very call ``Machine.simulate`` (or ``track``) would make, so each result equals
the one-by-one result to the bit; the runs go to a pool of threads, and the compiled loops
release the GIL (machine_core), so that the threads run on all cores.  The machines may differ
in every Params field and option.

    from stewart_sim import Machine, Model, batch
    results = batch.simulate_many([Machine(Model(params=p)) for p in variants], voltages, 1e-5)
"""
import os
from concurrent.futures import ThreadPoolExecutor, as_completed

from .checks import count
from .machine import Machine, SimulationError

ERRORS = ("raise", "keep")
"""What a run that stops does: raise its SimulationError (after the other runs finish), or keep
it in the results list in the run's place."""


def _jobs(machines, inputs, what):
    """[(machine, input)]: one machine for every input, or one input for every machine, or as many of each."""
    many_machines = isinstance(machines, (list, tuple))
    many_inputs = isinstance(inputs, (list, tuple))
    machines = list(machines) if many_machines else [machines]
    inputs = list(inputs) if many_inputs else [inputs]
    if not machines or not inputs:
        raise ValueError(f"machines and {what} must not be empty")
    for k, machine in enumerate(machines):
        if not isinstance(machine, Machine):
            raise ValueError(f"machines[{k}] must be a Machine, got {type(machine).__name__}")
    if len(machines) == 1:
        machines = machines * len(inputs)
    if len(inputs) == 1:
        inputs = inputs * len(machines)
    if len(machines) != len(inputs):
        raise ValueError(f"{len(machines)} machines for {len(inputs)} {what}: give one of them, or as many of each")
    return list(zip(machines, inputs))


def workers_for(workers, n_runs) -> int:
    """Threads to use: ``workers`` (a whole number >= 1), else the cores this process may use."""
    if workers is None:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
        return max(1, min(cores, n_runs))
    return max(1, min(count(workers, "workers", minimum=1), n_runs))


def run_many(calls, workers=None, errors="raise", progress=None) -> list:
    """The results of calls (functions of no argument) in the pool, in their order."""
    if errors not in ERRORS:
        raise ValueError(f"errors must be one of {', '.join(ERRORS)}, got {errors!r}")
    results = [None] * len(calls)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(calls), unit="run", leave=False)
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
                raise SimulationError(f"run {k}: {result}", result.result) from result
    return results


def simulate_many(machines, inputs, dt, record_every=1, workers=None, errors="raise", progress=None,
                  **options) -> list:
    """``[machine.simulate(input, dt, record_every=record_every, **options)]`` for each pair, on
    ``workers`` threads (default: every core).  ``machines``: a Machine or a list; ``inputs``:
    one voltage input (an (n_steps, 6) array or a function of t, see Machine.simulate) or a
    list; one of either is shared by all runs.  ``errors``: "raise" or "keep" (ERRORS);
    ``progress``: a bar that counts runs."""
    jobs = _jobs(machines, inputs, "inputs")
    calls = [lambda m=m, i=i: m.simulate(i, dt, record_every=record_every, progress=False, **options)
             for m, i in jobs]
    return run_many(calls, workers, errors, progress)


def track_many(machines, references, dt, controller=None, record_every=1, workers=None, errors="raise",
               progress=None, **options) -> list:
    """``[machine.track(reference, dt, controller=controller, record_every=record_every,
    **options)]`` for each pair (references: trajectories, lengths or rows; see Machine.track),
    as ``simulate_many``.  ``controller`` is shared; a list gives one per run."""
    jobs = _jobs(machines, references, "references")
    controllers = controller if isinstance(controller, list) else [controller] * len(jobs)
    if len(controllers) != len(jobs):
        raise ValueError(f"{len(controllers)} controllers for {len(jobs)} runs")
    calls = [lambda m=m, r=r, c=c: m.track(r, dt, controller=c, record_every=record_every, progress=False, **options)
             for (m, r), c in zip(jobs, controllers)]
    return run_many(calls, workers, errors, progress)
