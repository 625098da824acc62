"""Where a sweep's runs execute: the local cores (threads, ``machine.batch.run_many``) or a Dask
distributed cluster (chunks of runs per task); Ctrl-C stops starting new runs."""

from __future__ import annotations

import inspect
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from ...core.errors import ArgumentError
from ...machine.batch import run_many, workers_for
from .partial import PartialFile
from .plan import SweepPlan
from .runs import RunRow, run_chunk, run_one

__all__ = ["run_local", "run_dask", "workers_for_local", "distributed_module", "client_of"]


@contextmanager
def _stop_on_interrupt(stop: threading.Event) -> Iterator[None]:
    """Ctrl-C sets ``stop`` (the runs not started are then skipped) before KeyboardInterrupt."""
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return

    def handler(number: int, frame: Any) -> None:
        """Set ``stop``, then raise KeyboardInterrupt."""
        stop.set()
        signal.default_int_handler(number, frame)

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def run_local(
    plan: SweepPlan,
    jobs: list[tuple[int, dict[str, Any]]],
    partial: PartialFile,
    workers: int | None,
) -> int:
    """Run the jobs on local threads (batch.run_many); Ctrl-C skips the runs not started.

    Parameters
    ----------
    plan : SweepPlan
        The sweep.
    jobs : list of (int, dict)
        (run index, values) of the runs to do.
    partial : PartialFile
        Where each finished run's row is appended.
    workers : int or None
        Threads (default every core).

    Returns
    -------
    int
        The threads used.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C, once the runs started have ended.
    """
    stop = threading.Event()
    path, data = plan.path, plan.data

    def call(index: int, values: dict[str, Any]) -> RunRow | None:
        """Run one job and append its row (None: skipped after a stop)."""
        if stop.is_set():
            return None
        try:
            row = run_one(path, data, index, values)
        except BaseException:
            stop.set()
            raise
        partial.append(row)
        return row

    calls = [lambda index=index, values=values: call(index, values) for index, values in jobs]
    with _stop_on_interrupt(stop):
        run_many(calls, workers=workers, errors="raise")
    return workers_for_local(workers, len(jobs))


def workers_for_local(workers: int | None, n_runs: int) -> int:
    """The threads a local sweep of ``n_runs`` uses (``batch.workers_for``, at least one run).

    Parameters
    ----------
    workers : int or None
        The threads asked for (default every core).
    n_runs : int
        The runs.

    Returns
    -------
    int
        The threads.
    """
    return workers_for(workers, max(1, n_runs))


def distributed_module() -> Any:
    """The dask.distributed module (optional: the ``sweep`` extra).

    Returns
    -------
    module
        ``distributed``.

    Raises
    ------
    ImportError
        Naming the extra, where it is not installed.
    """
    try:
        import distributed  # optional dependency: the "sweep" extra
    except ImportError:
        raise ImportError(
            'a sweep on a Dask cluster needs dask.distributed: pip install "stewart-sim[sweep]" '
            '(or pip install "dask[distributed]")'
        ) from None
    return distributed


def client_of(scheduler: Any) -> tuple[Any, bool]:
    """The Dask client of a scheduler.

    Parameters
    ----------
    scheduler : str or distributed.Client
        A scheduler address ("tcp://host:port") or a client.

    Returns
    -------
    (distributed.Client, bool)
        The client, and whether we opened it (then we close it).

    Raises
    ------
    ArgumentError
        Naming "scheduler", for what is neither, or an address we cannot connect to.
    ImportError
        If dask.distributed is not installed.
    """
    distributed = distributed_module()
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    if not isinstance(scheduler, str) or not scheduler:
        raise ArgumentError(
            "scheduler",
            f"must be a scheduler address such as tcp://host:8786 or a "
            f"distributed.Client, got {scheduler!r}",
        )
    try:
        return distributed.Client(scheduler, timeout="20s"), True
    except (OSError, TimeoutError, ValueError) as e:
        raise ArgumentError(
            "scheduler", f"cannot connect to the Dask scheduler {scheduler}: {e}"
        ) from None


def run_dask(
    plan: SweepPlan,
    jobs: list[tuple[int, dict[str, Any]]],
    partial: PartialFile,
    scheduler: Any,
    workers: int | None,
    chunk_size: int | None,
) -> tuple[int, int, int, Any]:
    """Run the jobs on a Dask cluster in chunks (``runs.run_chunk`` per task).

    Parameters
    ----------
    plan : SweepPlan
        The sweep.
    jobs : list of (int, dict)
        (run index, values) of the runs to do.
    partial : PartialFile
        Where each finished run's row is appended.
    scheduler : str or distributed.Client
        The cluster (``client_of``).
    workers : int or None
        For the chunk size (default the cluster's threads).
    chunk_size : int or None
        Runs per task (default max(1, runs // (4 * workers))).

    Returns
    -------
    (int, int, int, str or None)
        Workers, chunk size, tasks, the scheduler's address.

    Raises
    ------
    ArgumentError
        For a bad scheduler.
    ImportError
        If dask.distributed is not installed.
    """
    distributed = distributed_module()
    client, own = client_of(scheduler)
    try:
        if workers is None:
            info = (
                client.scheduler_info(n_workers=-1)
                if _takes_n_workers(client)
                else client.scheduler_info()
            )
            workers = max(1, sum(w.get("nthreads", 1) for w in info.get("workers", {}).values()))
        if chunk_size is None:
            chunk_size = max(1, len(jobs) // (4 * workers))
        chunks = [jobs[k : k + chunk_size] for k in range(0, len(jobs), chunk_size)]
        futures = [
            client.submit(run_chunk, str(plan.path), plan.data, chunk, pure=False)
            for chunk in chunks
        ]
        try:
            for _, rows in distributed.as_completed(futures, with_results=True):
                for row in rows:
                    partial.append(row)
        except BaseException:
            client.cancel(futures)
            raise
        address = (
            getattr(client.scheduler, "address", None)
            if not isinstance(scheduler, str)
            else scheduler
        )
        return workers, chunk_size, len(chunks), address
    finally:
        if own:
            client.close()


def _takes_n_workers(client: Any) -> bool:
    """Whether the client's ``scheduler_info`` takes ``n_workers`` (newer distributed)."""
    try:
        return "n_workers" in inspect.signature(client.scheduler_info).parameters
    except (TypeError, ValueError):
        return False
