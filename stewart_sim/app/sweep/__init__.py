"""Parameter sweeps and Monte Carlo over a ``simulate`` TOML file, on the local cores or on a
Dask distributed cluster: the Python API behind ``stewart-sim sweep FILE.toml``.

The file is a ``simulate`` file (examples/simulate.toml) plus a ``[sweep]`` table
(examples/sweep.toml)::

    [sweep]                                   # a product sweep: the Cartesian product of the arrays
    "params.platform_mass" = [1.0, 1.5]       # dotted names of the run file's keys
    "controller.kp" = [2e4, 4e4]

    [sweep.random]                            # Monte Carlo: `samples` draws of each distribution
    seed = 1
    samples = 100
    "params.platform_inertia_z" = {distribution = "normal", mean = 0.005, std = 2e-4}
    "controller.kd" = {distribution = "uniform", low = 0.0, high = 50.0}

Runs: with both tables, every point of the product is run with every sample (the same samples
at every point: common random numbers); run index = point * samples + sample, points in the
order of ``itertools.product`` over the names in the file's order.  Sample i is drawn by
``numpy.random.default_rng(SeedSequence(seed, spawn_key=(i,)))``, the names in sorted order,
so it depends on the seed, i and the distributions only (not on the chunks, the workers, the
number of samples or the order of the keys).

Each run is the file's tables with its values substituted (a copy), built and checked by
``config.config_from_data`` as ``simulate`` would.  Before any run starts, each distinct value of
the product and each random name's smallest and largest draw are checked (``plan.checked_runs``:
a few runs, not a million), and every run is checked again as it starts; a bad value is refused
naming its run index and key.  Swept values and distributions must be finite numbers, and the
digest covers the contents of the files the tables name (``plan.input_files``).  A run is
``machine.track`` (tracking inputs) or ``machine.simulate`` (voltages) as in ``runs.run_config``,
without files; its metrics are one row of ``sweep.csv`` (``plan.columns``).  Rows are appended
to ``sweep.partial.csv`` as runs end (a row edited to hold nan or inf is computed again); a
later call with the same definition skips the runs already there, and when every run is done
sweep.csv, sweep.json and sweep.png appear together (files.RunFolder) and the partial file
goes::

    from stewart_sim.app import sweep
    outcome = sweep.run_sweep("examples/sweep.toml", out="sweep_results")            # local threads
    outcome = sweep.run_sweep("examples/sweep.toml", scheduler="tcp://10.0.0.5:8786")  # Dask
    print(sweep.sweep_summary(outcome))

The package's rooms: ``plan`` (the definition), ``runs`` (one run's row), ``partial`` (the
partial file and the folder's lock), ``execute`` (local threads or Dask); this module runs a
sweep and writes its files; its figure is ``viz.figures.sweep_figure``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...analysis.metrics import METRICS
from ...core.checks import count
from ...core.errors import ArgumentError
from ...io.files import RunFolder, atomic_open, parameters_record, write_json
from ...machine.progress import progress_bar
from ...viz.figures import sweep_figure
from ...viz.plots import save_png
from .execute import (
    SCHEDULER_TIMEOUT_S,
    WORKERS_TIMEOUT_S,
    check_timeout,
    distributed_module,
    run_dask,
    run_local,
)
from .partial import PartialFile, cell, exclusive, line
from .plan import SweepPlan, columns, plan_sweep, run_config_of
from .runs import RunRow

__all__ = [
    "SweepOutcome",
    "run_sweep",
    "sweep_csv_text",
    "sweep_summary",
    "plan_sweep",
    "SweepPlan",
    "SCHEDULER_TIMEOUT_S",
    "WORKERS_TIMEOUT_S",
]


@dataclass
class SweepOutcome:
    """What ``run_sweep`` ran and wrote.

    Parameters
    ----------
    plan : SweepPlan
        The sweep's definition.
    rows : list of dict
        By run index: {"run", the dotted names..., "status", the METRICS...} (None: an empty
        cell).
    written : list of pathlib.Path
        The paths of sweep.csv, sweep.json, sweep.png.
    computed : int
        The runs computed by this call.
    reused : int
        The rows taken from the partial file of an interrupted call.
    elapsed_s : float
        The wall time of the runs of this call, s.
    settings : dict, optional
        How the runs were executed: scheduler, workers, chunk_size, tasks.
    """

    plan: SweepPlan
    rows: list[
        dict[str, Any]
    ]  # run index -> {"run", dotted names..., "status", METRICS...} (None: empty cell)
    written: list[Path]  # paths of sweep.csv, sweep.json, sweep.png
    computed: int  # runs computed by this call
    reused: int  # rows taken from the partial file of an interrupted call
    elapsed_s: float  # wall time of the runs of this call
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> int:
        """The number of runs whose status is not "ok"."""
        return sum(row["status"] != "ok" for row in self.rows)

    @property
    def runs_per_s(self) -> float | None:
        """The runs computed per second of wall time (None where none were computed)."""
        return self.computed / self.elapsed_s if self.computed and self.elapsed_s > 0 else None


def run_sweep(
    path: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    scheduler: Any = None,
    workers: int | None = None,
    chunk_size: int | None = None,
    progress: bool | None = None,
    log: Callable[[str], None] | None = None,
    scheduler_timeout: float = SCHEDULER_TIMEOUT_S,
    workers_timeout: float = WORKERS_TIMEOUT_S,
) -> SweepOutcome:
    """Run the sweep of a TOML file and write DIR/sweep.csv, sweep.json, sweep.png.

    The table is the same on the local cores and on Dask, to the bit.  An interrupted sweep
    keeps its rows in DIR/sweep.partial.csv and the next call resumes from them.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file: a ``simulate`` file with a [sweep] table.
    out : str or os.PathLike, optional
        DIR (default the file's [output] dir, else "results").
    scheduler : str or distributed.Client, optional
        None for the local cores (threads, batch.run_many), or a Dask scheduler address
        "tcp://host:port" or a ``distributed.Client``: chunks of ``chunk_size`` runs per task.
    workers : int, optional
        Local threads (default every core); on Dask, default the cluster's threads.
    chunk_size : int, optional
        Runs per Dask task (default max(1, runs // (4 * workers))).
    progress : bool, optional
        A bar that counts runs.
    log : callable, optional
        A function of one line.
    scheduler_timeout : float, optional
        With a scheduler address: how long it has to accept the connection and answer, s
        (default 20); past it, or if it is not a Dask scheduler, ArgumentError.
    workers_timeout : float, optional
        With a scheduler: how long to wait for a first worker where the cluster has none, s
        (default 300), saying so on ``log``; past it, ArgumentError.

    Returns
    -------
    SweepOutcome
        The rows, the files and how the runs went.

    Raises
    ------
    ConfigError
        For a bad sweep definition or run (naming the run index and the key).
    ArgumentError
        For bad workers, chunk_size, scheduler (no answer in time, not a Dask scheduler, no
        worker in time), timeouts or out (not writable), or another sweep writing into DIR.
    ImportError
        With a scheduler, if dask.distributed is not installed.
    """
    log = log or (lambda line: None)
    if workers is not None:
        try:
            workers = count(workers, "workers", minimum=1)
        except ValueError as e:
            raise ArgumentError("workers", str(e)) from None
    if chunk_size is not None:
        try:
            chunk_size = count(chunk_size, "chunk_size", minimum=1)
        except ValueError as e:
            raise ArgumentError("chunk_size", str(e)) from None
    scheduler_timeout = check_timeout(scheduler_timeout, "scheduler_timeout")
    workers_timeout = check_timeout(workers_timeout, "workers_timeout")
    if scheduler is not None:  # a clear error before any work
        distributed = distributed_module()
        if not (
            isinstance(scheduler, distributed.Client) or (isinstance(scheduler, str) and scheduler)
        ):
            raise ArgumentError(
                "scheduler",
                f"must be a scheduler address such as tcp://host:8786 or a "
                f"distributed.Client, got {scheduler!r}",
            )
    t0 = time.perf_counter()
    plan = plan_sweep(path)
    checked_s = time.perf_counter() - t0
    out = Path(plan.out if out is None else out)
    if out.exists() and not out.is_dir():
        raise ArgumentError("out", f"{out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ArgumentError("out", f"cannot write into {out}: {e.strerror or e}") from None
    if not os.access(out, os.W_OK | os.X_OK):  # a read-only folder (root may still write)
        raise ArgumentError("out", f"cannot write into {out}: the folder is not writable")
    n_runs = len(plan.values)
    with exclusive(out):
        partial = PartialFile(out, plan)
        done = partial.read()
        if partial.discarded:
            log(f"{partial.path}: rows of another sweep definition, not reused")
        if partial.refused:
            index, why = partial.refused[0]
            log(
                f"{partial.path}: {len(partial.refused)} row(s) not reused, computed again "
                f"(run {index}: {why})"
            )
        if done:
            log(f"resuming: {len(done)} of {n_runs} runs already in {partial.path}")
        reused = len(done)
        jobs = [(index, plan.values[index]) for index in range(n_runs) if index not in done]
        bar = progress_bar(n_runs, progress or False, "sweep", unit="run")
        if bar is not None and reused:
            bar.update(reused)
        rows = dict(done)

        def on_row(row: RunRow) -> None:
            """Keep a finished run's row and count it on the bar."""
            rows[row.index] = row
            if bar is not None:
                bar.update(1)

        partial.on_row = on_row
        settings: dict[str, Any] = {
            "scheduler": None,
            "workers": None,
            "chunk_size": None,
            "tasks": None,
        }
        start = time.perf_counter()
        try:
            partial.start(done)
            if jobs and scheduler is None:
                settings["workers"] = run_local(plan, jobs, partial, workers)
            elif jobs:
                w, size, tasks, address = run_dask(
                    plan,
                    jobs,
                    partial,
                    scheduler,
                    workers,
                    chunk_size,
                    scheduler_timeout,
                    workers_timeout,
                    log,
                )
                settings.update(scheduler=address, workers=w, chunk_size=size, tasks=tasks)
        finally:
            partial.close()
            if bar is not None:
                bar.close()
        elapsed = time.perf_counter() - start
        missing = [index for index in range(n_runs) if index not in rows]
        if missing:
            raise RuntimeError(f"sweep: runs {missing[:5]} did not report a row")
        table = [_row_dict(plan, rows[index]) for index in range(n_runs)]
        outcome = SweepOutcome(plan, table, [], len(jobs), reused, elapsed, settings)
        written = _write(outcome, out, checked_s)
        partial.path.unlink(missing_ok=True)
    outcome.written = written
    return outcome


def _row_dict(plan: SweepPlan, row: RunRow) -> dict[str, Any]:
    """A run's row as a dict: run, its swept values, status, the metrics."""
    return {"run": row.index, **plan.values[row.index], "status": row.status, **row.metrics}


def sweep_csv_text(outcome: SweepOutcome) -> str:
    """The text of sweep.csv.

    Parameters
    ----------
    outcome : SweepOutcome
        The sweep.

    Returns
    -------
    str
        The header (``columns``), then a row per run by run index.
    """
    names = outcome.plan.names
    return line(columns(names)) + "".join(
        line(
            [
                str(row["run"]),
                *(cell(row[k]) for k in names),
                row["status"],
                *(cell(row[k]) for k in METRICS),
            ]
        )
        for row in outcome.rows
    )


def _write(outcome: SweepOutcome, out: Path, checked_s: float) -> list[Path]:
    """Write sweep.csv, sweep.json (the record of run 0's parameters and the definition) and
    sweep.png together; their final paths."""
    plan = outcome.plan
    folder = RunFolder(out)
    with folder:
        with atomic_open(folder.path("sweep.csv")) as f:
            f.write(sweep_csv_text(outcome))
        base = run_config_of(plan.path, plan.data, 0, plan.values[0])
        record = parameters_record(
            base.machine.model.params,
            command="sweep",
            config=str(plan.path),
            kind=plan.kind,
            definition=plan.definition(),
            tables=plan.data,
            digest=plan.digest,
            runs=len(plan.values),
            names=plan.names,
            model=base.model,
            dt_s=base.dt,
            duration_s=base.n_steps * base.dt,
            record_every=base.record_every,
            columns={k: {"unit": u, "doc": d} for k, (u, d) in METRICS.items()},
            execution={
                **outcome.settings,
                "computed": outcome.computed,
                "reused": outcome.reused,
                "failed": outcome.failed,
                "elapsed_s": outcome.elapsed_s,
                "checked_s": checked_s,
                "runs_per_s": outcome.runs_per_s,
            },
            sampling=(
                "sample i: numpy default_rng(SeedSequence(seed, spawn_key=(i,))), names in sorted "
                "order; "
                "run index = point of the product * samples + sample"
            )
            if plan.random
            else None,
            params_note="the parameters of run 0; each run's swept values are in sweep.csv",
        )
        write_json(folder.path("sweep.json"), record)
        if plan.plot:
            save_png(sweep_figure(plan, outcome.rows), folder.path("sweep.png"))
    return [folder.final(n) for n in folder.names]


SUMMARIZED = ("E_mm", "rms_error_mm", "peak_voltage_V", "peak_current_A", "peak_thrust_N")
"""The metrics whose ranges the summary prints."""


def sweep_summary(outcome: SweepOutcome) -> str:
    """Lines for the terminal.

    Parameters
    ----------
    outcome : SweepOutcome
        The sweep.

    Returns
    -------
    str
        The runs, the throughput, each metric's range, the first failure, the files.
    """
    rows = outcome.rows
    rate = outcome.runs_per_s
    lines = [
        f"{outcome.plan.path.name}: {outcome.plan.kind} sweep over "
        f"{', '.join(outcome.plan.names)}: "
        f"{len(rows)} runs ({outcome.computed} computed, {outcome.reused} resumed, "
        f"{outcome.failed} failed)"
        + (f" in {outcome.elapsed_s:.1f} s, {rate:.2f} runs/s" if rate else "")
    ]
    for key in (*SUMMARIZED, "end_stop_legs"):
        values = [row[key] for row in rows if row[key] is not None]
        if values:
            lines.append(
                f"  {key:<16} min {min(values):12.6g}  mean {np.mean(values):12.6g}  max "
                f"{max(values):12.6g}"
            )
    for row in rows:
        if row["status"] != "ok":
            lines.append(f"  run {row['run']}: {row['status']}")
            break
    lines.append("wrote " + ", ".join(str(p) for p in outcome.written))
    return "\n".join(lines)
