"""Run independent jobs (trials, sweep points): in this process, in a local process pool, or on a Dask cluster.

A job is a picklable module-level function with its arguments. Workers create their own physics clients; the
parent never holds one while a pool runs; each worker uses one BLAS/OpenMP thread. A job that raises, hangs past
its wall-clock timeout, or kills its worker process comes back as a JobResult with an error and its kind (error,
wall_timeout, crash), and the rest of the batch goes on.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import CancelledError as FutureCancelled
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from dgrasp.errors import one_line

DASK_CONNECT_S = 10.0  # how long a Dask client waits for its scheduler (s)
STOP_CODES = (-signal.SIGTERM, -signal.SIGINT)  # a worker ended by these was stopped, not crashed


class BackendLost(RuntimeError):
    """The cluster running the jobs went away (its scheduler died, the connection was lost): the jobs still
    pending have no result, which is not theirs to carry."""


@dataclass(frozen=True)
class Job:
    key: str
    fn: Callable[..., Any]
    args: tuple = ()


@dataclass(frozen=True)
class JobResult:
    """A finished job: its value, or `error` (a one-line reason), its kind (error: the job raised; wall_timeout: no
    result within the wall-clock limit; crash: the worker process died) and detail."""

    key: str
    value: Any = None
    error: str | None = None
    detail: str = ""
    wall_s: float = 0.0
    kind: str = ""

    @property
    def ok(self) -> bool:
        return self.error is None


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def _call(fn: Callable[..., Any], args: tuple) -> tuple[Any, float]:
    start = time.perf_counter()
    return fn(*args), time.perf_counter() - start


THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _worker_init() -> None:
    """In each worker: one thread per process (pebble's workers already end on SIGTERM and ignore SIGINT)."""
    for name in THREAD_VARS:
        os.environ.setdefault(name, "1")


@contextlib.contextmanager
def sigterm_as_interrupt():
    """While the block runs (in the main thread), SIGTERM raises KeyboardInterrupt like Ctrl-C does."""

    def interrupt(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class Interrupts:
    """The SIGINT/SIGTERM count of an interrupt_once block; `deferred()` holds even the first one back."""

    def __init__(self) -> None:
        self.count = 0
        self._defer = False

    def __call__(self, signum, frame) -> None:
        self.count += 1
        if self.count == 1 and not self._defer:
            raise KeyboardInterrupt(f"signal {signum}")
        if self.count == 2 or (self.count == 1 and self._defer):  # said once; os.write, as print may not reenter
            with contextlib.suppress(OSError):
                os.write(2, b"dgrasp: stopping: the finished trials and run.json are being written\n")

    @contextlib.contextmanager
    def deferred(self):
        """While the block runs no signal interrupts it (each is counted, and noted)."""
        self._defer = True
        try:
            yield
        finally:
            self._defer = False


@contextlib.contextmanager
def interrupt_once():
    """While the block runs (in the main thread), the first SIGINT or SIGTERM raises KeyboardInterrupt and every
    later one is only counted and noted, so the clean-up after the first (stopping the workers, writing the tables
    and run.json, printing how to resume) is never cut short by a second Ctrl-C. Yields the Interrupts; a block
    inside another shares its count."""
    if isinstance(signal.getsignal(signal.SIGINT), Interrupts):  # inside another such block: it goes on counting
        yield signal.getsignal(signal.SIGINT)
        return
    interrupts = Interrupts()
    try:
        previous = {
            sig: signal.signal(sig, interrupts)
            for sig in (signal.SIGINT, signal.SIGTERM)
            if signal.getsignal(sig) is not signal.SIG_IGN  # ignored on entry (`cmd &`): it stays ignored
        }
    except ValueError:  # not the main thread: leave signals alone
        yield interrupts
        return
    try:
        yield interrupts
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run_jobs(
    jobs: Sequence[Job],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    label: str = "",
    timeout: float | None = None,
    backend: str = "local",
    scheduler: str | None = None,
) -> list[JobResult]:
    """Run every job and return the results in job order."""
    order = {job.key: i for i, job in enumerate(jobs)}
    results = list(iter_jobs(jobs, workers, progress, timeout, backend, scheduler))
    return sorted(results, key=lambda r: order[r.key])


def iter_jobs(
    jobs: Sequence[Job],
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    timeout: float | None = None,
    backend: str = "local",
    scheduler: str | None = None,
) -> Iterator[JobResult]:
    """Yield each job's result as it finishes (completion order)."""
    jobs = list(jobs)
    if not jobs:
        return
    workers = default_workers() if workers is None else workers
    if backend == "dask":
        source = _dask(jobs, workers, timeout, scheduler)
    elif workers <= 1 or len(jobs) == 1:
        source = _serial(jobs)
    else:
        source = _pool(jobs, min(workers, len(jobs)), timeout)
    for done, result in enumerate(source, 1):
        if progress is not None:
            progress(done, len(jobs))
            if hasattr(progress, "job_done"):
                progress.job_done(result)
        yield result


def _serial(jobs: Iterable[Job]) -> Iterator[JobResult]:
    for job in jobs:
        start = time.perf_counter()
        try:
            value, wall = _call(job.fn, job.args)
        except Exception as exc:  # a failing job is a result, not the end of the batch
            yield JobResult(job.key, None, one_line(exc), traceback.format_exc(), time.perf_counter() - start, "error")
        else:
            yield JobResult(job.key, value, None, "", wall)


def _pool(jobs: Sequence[Job], workers: int, timeout: float | None) -> Iterator[JobResult]:
    from pebble import ProcessExpired, ProcessPool

    with ProcessPool(max_workers=workers, initializer=_worker_init) as pool:
        pending = {}
        try:
            for job in jobs:
                pending[pool.schedule(_call, args=(job.fn, job.args), timeout=timeout)] = job
            for future in _as_completed(pending):
                job = pending.pop(future)
                try:
                    value, wall = future.result()
                except FutureTimeout:
                    yield JobResult(job.key, None, _timeout_text(timeout), kind="wall_timeout")
                except ProcessExpired as exc:
                    if exc.exitcode in STOP_CODES:  # stopped like the batch (SIGTERM to the group): no result
                        raise KeyboardInterrupt(f"worker stopped by signal {-exc.exitcode}") from None
                    yield JobResult(job.key, None, f"crash: worker died (exit code {exc.exitcode})", kind="crash")
                except Exception as exc:
                    detail = getattr(exc, "traceback", "") or repr(exc)
                    yield JobResult(job.key, None, one_line(exc), detail, kind="error")
                else:
                    yield JobResult(job.key, value, None, "", wall)
        finally:
            for future in pending:
                future.cancel()
            pool.stop()
            pool.join()


def _as_completed(futures: dict) -> Iterator:
    from concurrent.futures import FIRST_COMPLETED, wait

    remaining = set(futures)
    while remaining:
        done, remaining = wait(remaining, return_when=FIRST_COMPLETED)
        yield from sorted(done, key=lambda f: futures[f].key)


def _timeout_text(timeout: float | None) -> str:
    return f"timeout: no result within {timeout:g} s wall"


def _dask(jobs: Sequence[Job], workers: int, timeout: float | None, scheduler: str | None) -> Iterator[JobResult]:
    try:
        from distributed import Client, KilledWorker, LocalCluster, as_completed
    except ImportError:
        raise RuntimeError('the dask backend needs the dask extra: pip install -e ".[dask]"') from None
    with contextlib.ExitStack() as stack:
        stack.enter_context(_quiet_logger("distributed"))  # dgrasp reports what goes wrong, in one line
        if scheduler:
            client = stack.enter_context(Client(scheduler, timeout=DASK_CONNECT_S))
        else:
            cluster = stack.enter_context(
                LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
            )
            client = stack.enter_context(Client(cluster))
        futures = {
            client.submit(_call, job.fn, job.args, key=f"dgrasp-{job.key}-{id(jobs)}", pure=False): job for job in jobs
        }
        for future in as_completed(list(futures)):
            job = futures[future]
            try:
                value, wall = future.result(timeout=timeout)
            except KilledWorker as exc:
                yield JobResult(job.key, None, f"crash: {one_line(exc)}", repr(exc), kind="crash")
            except (FutureTimeout, TimeoutError):
                yield JobResult(job.key, None, _timeout_text(timeout), kind="wall_timeout")
            except Exception as exc:
                if isinstance(exc, FutureCancelled) or client.status != "running":  # the cluster, not the job
                    where = scheduler or "the local cluster"
                    raise BackendLost(f"lost the Dask scheduler {where} mid-run ({one_line(exc)})") from None
                yield JobResult(job.key, None, one_line(exc), repr(exc), kind="error")
            else:
                yield JobResult(job.key, value, None, "", wall)


@contextlib.contextmanager
def _quiet_logger(name: str):
    """While the block runs, logger `name` and its children say nothing below CRITICAL (distributed logs a lost
    connection as a traceback on stderr)."""
    import logging

    names = [name, *(n for n in logging.root.manager.loggerDict if n.startswith(f"{name}."))]
    levels = {n: logging.getLogger(n).level for n in names}  # its children may set their own levels
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for n, level in levels.items():
            logging.getLogger(n).setLevel(level)


@dataclass
class _RichProgress:
    """A progress callback: progress(done, total) and job_done(result) from the runner (record(success) by hand)."""

    label: str
    total: int
    successes: int = 0
    recorded: int = 0
    _progress: Any = field(default=None, repr=False)
    _task: Any = field(default=None, repr=False)

    def __call__(self, done: int, total: int) -> None:
        if self._progress is not None:
            self._progress.update(self._task, completed=done, total=total)

    def record(self, success: bool) -> None:
        """Count one finished job, and whether it succeeded, for the bar's `successes` column."""
        self.successes += bool(success)
        self.recorded += 1
        if self._progress is not None:
            self._progress.update(self._task, successes=f"{self.successes} succeeded")

    def job_done(self, result: JobResult) -> None:
        """Called by the runner for each result: a trial's row.success or a sweep point's `reachable` counts."""
        success = _succeeded(result.value) if result.ok else False
        if success is not None:
            self.record(success)


def _succeeded(value: Any) -> bool | None:
    """Whether a job's value says it succeeded: a trial job's row.success, a sweep row's reachable; else None."""
    row = value.get("row", value) if isinstance(value, dict) else None
    if isinstance(row, dict):
        for key in ("success", "reachable"):
            if isinstance(row.get(key), bool | np.bool_):
                return bool(row[key])
    return None


def show_progress() -> bool:
    """Draw bars when stderr is a terminal, and not under CI or TERM=dumb; DGRASP_PROGRESS=1 or 0 decides."""
    forced = os.environ.get("DGRASP_PROGRESS")
    if forced in ("0", "1"):
        return forced == "1"
    return sys.stderr.isatty() and not os.environ.get("CI") and os.environ.get("TERM") != "dumb"


@contextlib.contextmanager
def rich_progress(label: str, total: int):
    """A progress bar on stderr: done/total, successes so far (when recorded), elapsed time and ETA. Quiet when
    show_progress() says so (pipes, CI)."""
    bar = _RichProgress(label, total)
    if not show_progress():
        yield bar
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[successes]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=False,
    ) as progress:
        bar._progress, bar._task = progress, progress.add_task(label, total=total or None, successes="")
        yield bar
