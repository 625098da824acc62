"""Where a sweep's runs execute: the local cores (threads, ``machine.batch.run_many``) or a Dask
distributed cluster (chunks of runs per task); Ctrl-C stops starting new runs."""

from __future__ import annotations

import asyncio
import inspect
import math
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from ...core.errors import ArgumentError
from ...machine.batch import run_many, workers_for
from .partial import PartialFile
from .plan import SweepPlan
from .runs import RunRow, run_chunk, run_one

__all__ = [
    "SCHEDULER_TIMEOUT_S",
    "WORKERS_TIMEOUT_S",
    "run_local",
    "run_dask",
    "workers_for_local",
    "distributed_module",
    "check_timeout",
    "probe_scheduler",
    "client_of",
]

SCHEDULER_TIMEOUT_S = 20.0
"""How long a Dask scheduler has to accept the connection and answer, s (``scheduler_timeout``)."""
WORKERS_TIMEOUT_S = 300.0
"""How long a sweep waits for the first worker of a cluster that has none, s
(``workers_timeout``)."""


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


def check_timeout(value: Any, name: str) -> float:
    """A timeout in seconds: a finite number > 0.

    Parameters
    ----------
    value : int or float
        The timeout, s.
    name : str
        Its argument's name, for the error.

    Returns
    -------
    float
        The timeout, s.

    Raises
    ------
    ArgumentError
        Naming ``name``, for what is not a finite number > 0.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ArgumentError(name, f"{name} must be a number of seconds, got {value!r}")
    try:
        seconds = float(value)
    except OverflowError:
        raise ArgumentError(name, f"{name} is too large for a float") from None
    if not (math.isfinite(seconds) and seconds > 0):
        raise ArgumentError(name, f"{name} must be a finite number of seconds > 0, got {value!r}")
    return seconds


def probe_scheduler(address: str, timeout: float) -> dict[str, Any]:
    """Ask the server at ``address`` who it is (Dask's "identity"), within ``timeout``.

    ``distributed.Client`` waits without a limit for a server that accepts the connection and
    never answers, and allocates whatever a server that is not Dask announces; this probe has a
    deadline for the connection, the handshake and the answer, and refuses a reply that is not
    a Dask scheduler's.

    Parameters
    ----------
    address : str
        The scheduler's address, "tcp://host:port".
    timeout : float
        The deadline, s.

    Returns
    -------
    dict
        The scheduler's identity ("type", "address", "workers", ...).

    Raises
    ------
    ArgumentError
        Naming "scheduler": a malformed address, no connection, no answer within ``timeout``
        (naming the address and the timeout), or an answer that is not a Dask scheduler's.
    ImportError
        If dask.distributed is not installed.
    """
    distributed_module()
    from distributed.comm import connect  # optional dependency: the "sweep" extra
    from distributed.comm.addressing import parse_address, parse_host_port  # optional, as above
    from distributed.comm.core import CommClosedError  # optional, as above
    from distributed.comm.registry import get_backend  # optional, as above

    try:
        scheme, location = parse_address(address, strict=False)
        get_backend(scheme)
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except ValueError as e:
        raise ArgumentError(
            "scheduler", f"{address!r} is not a scheduler address such as tcp://host:8786: {e}"
        ) from None

    async def ask() -> Any:
        """Connect (with Dask's handshake), send "identity", read the answer."""
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    async def bounded() -> Any:
        """``ask`` with the deadline."""
        return await asyncio.wait_for(ask(), timeout)

    outcome: dict[str, Any] = {}

    def target() -> None:
        """Run the probe on its own event loop (the caller may be in one)."""
        try:
            outcome["reply"] = asyncio.run(bounded())
        except BaseException as e:  # reported by the caller
            outcome["error"] = e

    thread = threading.Thread(target=target, name="stewart-sim scheduler probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)  # the probe's own deadline ends it first
    error = outcome.get("error")
    late = thread.is_alive() or isinstance(error, (asyncio.TimeoutError, TimeoutError))
    if late:
        raise ArgumentError(
            "scheduler",
            f"the Dask scheduler {address} did not answer within {timeout:g} s "
            "(scheduler_timeout): it accepts connections but does not speak Dask's protocol, or "
            "is too busy",
        )
    if isinstance(error, CommClosedError):
        raise ArgumentError(
            "scheduler",
            f"{address} is not a Dask scheduler: it closed the connection without answering "
            "Dask's handshake",
        )
    if isinstance(error, OSError):
        raise ArgumentError(
            "scheduler",
            f"cannot connect to the Dask scheduler {address} within {timeout:g} s: {error}",
        )
    if isinstance(error, Exception):  # MemoryError, a decoding error...: not Dask's framing
        raise ArgumentError(
            "scheduler",
            f"{address} is not a Dask scheduler: its reply is not Dask's protocol "
            f"({type(error).__name__})",
        )
    if error is not None:  # KeyboardInterrupt, SystemExit in the probe's thread
        raise error
    reply = outcome.get("reply")
    kind = reply.get("type") if isinstance(reply, dict) else None
    if not (isinstance(reply, dict) and isinstance(kind, str) and kind.endswith("Scheduler")):
        what = f"a Dask {kind}" if isinstance(kind, str) else "not Dask"
        raise ArgumentError(
            "scheduler",
            f"{address} is not a Dask scheduler: it answers as {what}",
        )
    return reply


def client_of(scheduler: Any, timeout: float = SCHEDULER_TIMEOUT_S) -> tuple[Any, bool]:
    """The Dask client of a scheduler.

    Parameters
    ----------
    scheduler : str or distributed.Client
        A scheduler address ("tcp://host:port") or a client.
    timeout : float, optional
        For an address: how long the scheduler has to answer, s (``probe_scheduler``).

    Returns
    -------
    (distributed.Client, bool)
        The client, and whether we opened it (then we close it).

    Raises
    ------
    ArgumentError
        Naming "scheduler", for what is neither, an address we cannot connect to, that does not
        answer within ``timeout`` or that is not a Dask scheduler.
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
    probe_scheduler(scheduler, timeout)
    try:
        return distributed.Client(scheduler, timeout=f"{timeout}s"), True
    except (OSError, TimeoutError, asyncio.TimeoutError, ValueError) as e:
        raise ArgumentError(
            "scheduler", f"cannot connect to the Dask scheduler {scheduler}: {e}"
        ) from None


def _threads(client: Any) -> tuple[int, int]:
    """The cluster's (workers, threads) as the scheduler reports them."""
    info = (
        client.scheduler_info(n_workers=-1) if _takes_n_workers(client) else client.scheduler_info()
    )
    workers = info.get("workers", {})
    n = info.get("n_workers", len(workers))
    return (n if isinstance(n, int) else len(workers)), sum(
        w.get("nthreads", 1) for w in workers.values()
    )


def _wait_for_a_worker(
    client: Any, address: Any, timeout: float, log: Callable[[str], None]
) -> None:
    """Return once the cluster has a worker, saying so while waiting; ArgumentError naming
    "scheduler" if none joins within ``timeout``."""
    if _threads(client)[0] > 0:
        return
    log(
        f"sweep: the Dask scheduler {address} has no worker yet: waiting up to {timeout:g} s "
        "(workers_timeout) for one to join"
    )
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (TimeoutError, asyncio.TimeoutError):
        raise ArgumentError(
            "scheduler",
            f"the Dask scheduler {address} has no worker: none joined within {timeout:g} s "
            "(workers_timeout); start workers with: dask worker <address>",
        ) from None


def run_dask(
    plan: SweepPlan,
    jobs: list[tuple[int, dict[str, Any]]],
    partial: PartialFile,
    scheduler: Any,
    workers: int | None,
    chunk_size: int | None,
    scheduler_timeout: float = SCHEDULER_TIMEOUT_S,
    workers_timeout: float = WORKERS_TIMEOUT_S,
    log: Callable[[str], None] | None = None,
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
    scheduler_timeout : float, optional
        How long a scheduler address has to answer, s.
    workers_timeout : float, optional
        How long to wait for a first worker where the cluster has none, s (saying so on
        ``log``).
    log : callable, optional
        A function of one line.

    Returns
    -------
    (int, int, int, str or None)
        Workers, chunk size, tasks, the scheduler's address.

    Raises
    ------
    ArgumentError
        For a bad scheduler: no answer within ``scheduler_timeout``, not a Dask scheduler, or
        no worker within ``workers_timeout``.
    ImportError
        If dask.distributed is not installed.
    """
    distributed = distributed_module()
    client, own = client_of(scheduler, scheduler_timeout)
    try:
        address = (
            getattr(client.scheduler, "address", None)
            if not isinstance(scheduler, str)
            else scheduler
        )
        _wait_for_a_worker(client, address, workers_timeout, log or (lambda line: None))
        if workers is None:
            workers = max(1, _threads(client)[1])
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
