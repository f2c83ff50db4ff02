"""The Dask clusters of a study: the embedded one, an external scheduler, the workers' ceiling.

:func:`local_cluster` starts the embedded cluster (its settings and why);
:func:`connect` reaches an external scheduler within :data:`CONNECT_TIMEOUT_S` or says why not
(nothing listens, a port that accepts and stays silent, a server that is not Dask's);
:func:`max_workers` is the most worker processes the embedded cluster may have on this machine.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import signal
import threading
from collections.abc import Iterator
from typing import Any

from weldopt.errors import InputError

__all__ = [
    "CONNECT_TIMEOUT_S",
    "QUIET_CLUSTER",
    "WORKER_MEMORY_BYTES",
    "usable_cores",
    "physical_memory",
    "max_workers",
    "check_workers",
    "local_cluster",
    "connect",
    "client_for",
]

CONNECT_TIMEOUT_S = 5.0
"""How long to try to reach an external scheduler before giving up [s]."""

QUIET_CLUSTER = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
}
"""Dask settings of the embedded cluster: its monitors quieter (see :func:`local_cluster`)."""

WORKER_MEMORY_BYTES = 400 * 2**20
"""The memory one embedded worker process is counted for [bytes] (~400 MB: Python, NumPy,
CasADi, Pinocchio, coal and Dask imported, one seam NLP built; measured 230-380 MB)."""


def usable_cores() -> int:
    """The cores this process may run on (the embedded cluster's default worker count)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def physical_memory() -> int | None:
    """This machine's physical memory [bytes] (``os.sysconf``), ``None`` where it is not known."""
    try:
        n = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None
    return n if n > 0 else None


def max_workers() -> int:
    """The most worker processes of the embedded cluster on this machine.

    One per core (``os.cpu_count()``), and no more than the physical memory holds at
    :data:`WORKER_MEMORY_BYTES` each.
    """
    cores = os.cpu_count() or 1
    memory = physical_memory()
    by_memory = cores if memory is None else max(1, memory // WORKER_MEMORY_BYTES)
    return max(1, min(cores, by_memory))


def check_workers(n: int) -> None:
    """Refuse more embedded workers than :func:`max_workers`, naming both figures.

    Raises:
        InputError: ``n`` is more than this machine's cores or memory allow.
    """
    limit = max_workers()
    if n <= limit:
        return
    cores = os.cpu_count() or 1
    memory = physical_memory()
    mem = (
        "its memory is not known"
        if memory is None
        else f"its {memory / 2**30:.1f} GiB of memory hold {memory // WORKER_MEMORY_BYTES} workers at "
        f"~{WORKER_MEMORY_BYTES // 2**20} MB each"
    )
    raise InputError(
        f"--workers {n} is more than this machine can run: it has {cores} cores "
        f"(os.cpu_count()) and {mem}; use --workers {limit} or fewer (a worker is one "
        "process of one thread: more workers than cores plan no faster)"
    )


def _block_interrupts() -> bool:
    """Block ``SIGINT`` in this thread (the main thread only); whether it was blocked here."""
    if threading.current_thread() is not threading.main_thread():
        return False
    _start_resource_tracker()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    return signal.SIGINT not in old


def _start_resource_tracker() -> None:
    """Start multiprocessing's resource tracker now, from this thread, told to stay quiet.

    The first process spawn starts it, blocking and then *unblocking* ``SIGINT`` in the
    spawning thread (which would undo :func:`_block_interrupts` in the cluster's thread);
    started here, it leaves the block alone. After an interrupted run (which leaves with
    ``os._exit``, :func:`weldopt.cli.entry`) it unlinks the cluster's semaphores as it should,
    but would warn of "leaked semaphore objects": it gets ``-W ignore::UserWarning``.
    """
    import sys
    from multiprocessing import resource_tracker

    quiet = "ignore::UserWarning"
    sys.warnoptions.append(quiet)  # read into the tracker's command line when it is spawned
    try:
        resource_tracker.ensure_running()
    finally:
        sys.warnoptions.remove(quiet)


def _unblock_interrupts(blocked: bool) -> None:
    """Lift :func:`_block_interrupts`'s block; a ``SIGINT`` that came meanwhile is raised now."""
    if blocked:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


async def _identity(address: str, timeout: float) -> Any:
    from distributed.comm import connect as comm_connect

    comm = await comm_connect(address, timeout=timeout)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def _probe(address: str, timeout: float) -> str | None:
    """Why ``address`` is not a Dask scheduler answering within ``timeout`` [s] (``None``: it is).

    Dask's own connect has no bound on the handshake (a port that accepts and stays silent
    hangs ``Client`` for ever) and reads a non-Dask reply's first bytes as a frame length (an
    HTTP server's ``HTTP/1.1`` asks for 3 EiB): the scheduler is asked for its ``identity`` on a
    comm of its own, under one deadline, and its comm's logs are silenced meanwhile.
    """
    quiet = [logging.getLogger(n) for n in ("distributed.comm", "distributed.core", "asyncio")]
    levels = [q.level for q in quiet]
    for q in quiet:
        q.setLevel(logging.CRITICAL)
    try:
        reply = asyncio.run(asyncio.wait_for(_identity(address, timeout), timeout))
    except (TimeoutError, asyncio.TimeoutError):
        return f"nothing answered within {timeout:g} s"
    except (KeyboardInterrupt, SystemExit):
        raise
    except OSError as exc:
        return f"{type(exc).__name__}: {_short(exc)}"
    except Exception as exc:  # noqa: BLE001 - a garbled reply raises anything (MemoryError too)
        return (
            f"what answers there does not speak Dask's protocol ({type(exc).__name__} reading "
            "its reply; another server, such as the dashboard's port 8787 for the scheduler's 8786?)"
        )
    finally:
        for q, level in zip(quiet, levels, strict=True):
            q.setLevel(level)
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        kind = reply.get("type") if isinstance(reply, dict) else type(reply).__name__
        return f"what answers there is a Dask {kind!r}, not a scheduler"
    return None


def _short(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or "no message"
    return text if len(text) <= 120 else text[:117] + "..."


def connect(address: str, timeout: float | None = None) -> Any:
    """A :class:`distributed.Client` of the scheduler at ``address``, or a one-line error.

    Raises:
        InputError: Nothing listens there, what listens does not answer within ``timeout``
            (default :data:`CONNECT_TIMEOUT_S`), or it is not a Dask scheduler.
    """
    from distributed import Client

    t = CONNECT_TIMEOUT_S if timeout is None else timeout
    why = _probe(address, t)
    if why is None:
        try:
            return Client(address, timeout=t, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            why = f"{type(exc).__name__}: {_short(exc)}"
    raise InputError(
        f"cannot reach the Dask scheduler at {address}: {why}; start one with 'dask scheduler' "
        "(see docs/study.md) or leave out --scheduler to run on this machine"
    )


@contextlib.contextmanager
def client_for(scheduler: str | None, workers: int | None) -> Iterator[Any]:
    """A client of the external ``scheduler``, or of an embedded cluster of ``workers``.

    The embedded cluster has by default as many workers as usable cores, within
    :func:`max_workers`; more ``workers`` than that are refused (:func:`check_workers`).
    """
    from distributed import Client

    if scheduler is not None:
        with connect(scheduler) as client:
            yield client
        return
    if workers is not None:
        check_workers(workers)
    n = workers or min(usable_cores(), max_workers())
    with local_cluster(n) as cluster, Client(cluster, set_as_default=False) as client:
        yield client


@contextlib.contextmanager
def local_cluster(n_workers: int) -> Iterator[Any]:
    """The embedded cluster: ``n_workers`` worker processes of one thread each, on 127.0.0.1.

    Dask's nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536``
    (``distributed.nanny.pre-spawn-environ``), to hand freed memory back to the system at once;
    glibc then also stops raising its mmap threshold, so every array of more than 128 kB (a
    point's trajectory columns) is mapped and unmapped afresh, which made a point about 40 %
    slower on a worker than in this process (``bench/README.md``). A study's workers hold
    little memory: the variable is left unset for them.

    The cluster has no dashboard, so nothing reads what Dask's monitors gather for it: the
    workers' statistical profiler (a thread sampling the planning thread's stack every 10 ms,
    taking the GIL each time) is off, and the event-loop tick (20 ms), the system monitor
    (500 ms) and the nanny's memory monitor (100 ms) run at 1 s (:data:`QUIET_CLUSTER`).

    Both hold for the cluster's whole life, so that a worker the nanny starts again (after one
    died) gets them too: the settings stay set in this process until the cluster is closed
    (a nanny keeps a shallow copy of Dask's configuration), and so does the variable's absence
    (a nanny writes its variables into its own process's environment before it spawns, so
    after a cluster with Dask's defaults this process has it; it is put back at the end).
    Its workers ignore Ctrl-C, which the study's process handles, from the moment they are
    spawned: ``SIGINT`` is blocked in this thread while the cluster starts, so that every thread
    the cluster creates (its event loop, the threads that spawn the worker processes) and every
    worker process inherits the block (a terminal's Ctrl-C reaches the whole process group,
    and a worker still importing would print its traceback); this thread's own block is lifted
    once the cluster has started, so a Ctrl-C during the start-up is raised then, and the
    cluster closed. :mod:`weldopt.study.worker_signals` also ignores it in each worker.

    Yields:
        A started :class:`distributed.LocalCluster`, closed on exit.
    """
    import dask
    from distributed import Client, LocalCluster

    inherited = os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    blocked = _block_interrupts()
    try:
        with (
            dask.config.set(
                {
                    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                    **QUIET_CLUSTER,
                }
            ),
            LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                # no dashboard; the scheduler's HTTP server (it always starts one) on a free
                # port: with None it takes 8787, and another study's cluster there made
                # distributed warn on stderr ("Port 8787 is already in use")
                dashboard_address="127.0.0.1:0",
                scheduler_kwargs={"dashboard": False},
                silence_logs=logging.ERROR,
            ) as cluster,
            Client(cluster, set_as_default=False) as client,
        ):
            from weldopt.study.worker_signals import IgnoreInterrupt

            client.register_plugin(IgnoreInterrupt())  # kept by the scheduler for new workers
            _unblock_interrupts(blocked)  # a Ctrl-C of the start-up is raised here
            blocked = False
            yield cluster
    finally:
        _unblock_interrupts(blocked)
        if inherited is not None:
            os.environ["MALLOC_TRIM_THRESHOLD_"] = inherited
