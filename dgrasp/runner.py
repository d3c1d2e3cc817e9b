"""Run independent jobs (trials, sweep points): in this process, in a local process pool, or on a Dask cluster.

A job is a picklable module-level function with its arguments. Workers create their own physics clients; the
parent never holds one while a pool runs. A job that raises, hangs past its wall-clock timeout, or kills its
worker process comes back as a JobResult with an error, and the rest of the batch goes on.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Job:
    key: str
    fn: Callable[..., Any]
    args: tuple = ()


@dataclass(frozen=True)
class JobResult:
    """A finished job: its value, or `error` (a one-line reason: crash, timeout or exception) and detail."""

    key: str
    value: Any = None
    error: str | None = None
    detail: str = ""
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def _call(fn: Callable[..., Any], args: tuple) -> tuple[Any, float]:
    start = time.perf_counter()
    return fn(*args), time.perf_counter() - start


def _worker_init() -> None:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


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
        yield result


def _serial(jobs: Iterable[Job]) -> Iterator[JobResult]:
    for job in jobs:
        start = time.perf_counter()
        try:
            value, wall = _call(job.fn, job.args)
        except Exception as exc:  # a failing job is a result, not the end of the batch
            yield JobResult(job.key, None, _one_line(exc), traceback.format_exc(), time.perf_counter() - start)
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
                    yield JobResult(job.key, None, f"timeout: no result within {timeout:g} s wall")
                except ProcessExpired as exc:
                    yield JobResult(job.key, None, f"crash: worker died (exit code {exc.exitcode})")
                except Exception as exc:
                    yield JobResult(job.key, None, _one_line(exc), getattr(exc, "traceback", "") or repr(exc))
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


def _dask(jobs: Sequence[Job], workers: int, timeout: float | None, scheduler: str | None) -> Iterator[JobResult]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise RuntimeError('the dask backend needs the dask extra: pip install -e ".[dask]"') from None
    with contextlib.ExitStack() as stack:
        if scheduler:
            client = stack.enter_context(Client(scheduler))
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
            except Exception as exc:
                yield JobResult(job.key, None, _one_line(exc), repr(exc))
            else:
                yield JobResult(job.key, value, None, "", wall)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


@dataclass
class _RichProgress:
    label: str
    total: int
    _progress: Any = field(default=None, repr=False)
    _task: Any = field(default=None, repr=False)

    def __call__(self, done: int, total: int) -> None:
        if self._progress is not None:
            self._progress.update(self._task, completed=done, total=total)


@contextlib.contextmanager
def rich_progress(label: str, total: int):
    """A progress bar on stderr (quiet when stderr is not a terminal and DGRASP_PROGRESS is not set)."""
    bar = _RichProgress(label, total)
    show = sys.stderr.isatty() or os.environ.get("DGRASP_PROGRESS") == "1"
    if not show:
        yield bar
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=False,
    ) as progress:
        bar._progress, bar._task = progress, progress.add_task(label, total=total)
        yield bar
