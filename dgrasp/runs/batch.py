"""Many trials: a batch of grid settings run into one run folder, safely.

Before the folder is touched, everything that can be checked is (preflight: the output folder, the t_pose tables
and cache, the scheduler; the journal's finished trials). Then the folder is locked (one run at a time), spec.yaml
and run.json are written, and every finished trial is appended at once to DIR/trials.jsonl (dgrasp.runs.journal), so an
interrupted run loses nothing and `--resume` skips what is done. trials.csv, summary.csv and examples.csv are
rewritten atomically as the run goes and at the end. run.json ends `ok`, `interrupted` (SIGINT, SIGTERM) or
`failed` (an internal error, or every trial errored).
"""

from __future__ import annotations

import contextlib
import errno
import os
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from dgrasp import jobs as runner
from dgrasp.errors import StorageError, is_storage_error, note
from dgrasp.failures import Failure
from dgrasp.runs import journal, preflight
from dgrasp.runs.folders import RunFolder, locked_run
from dgrasp.runs.live_tables import FolderMoved, LiveTables
from dgrasp.runs.lock import check_free
from dgrasp.runs.tables import examples_frame, summary_frame, summary_text, trials_frame, wilson_interval
from dgrasp.spec import ExperimentSpec, SpecError, sections_json, with_overrides
from dgrasp.spec.grid import GridPoint, grid_points, spec_hash
from dgrasp.tpose import cache
from dgrasp.trial.recorder import TRIALS_SCHEMA

__all__ = [
    "Batch",
    "BatchOptions",
    "EvalResult",
    "GridPoint",
    "check_feasible",
    "examples_frame",
    "grid_points",
    "plan",
    "run",
    "run_batch",
    "summary_frame",
    "summary_text",
    "trials_frame",
    "wilson_interval",
]

STORAGE_FIX = {errno.ENOSPC: "Make room", errno.EDQUOT: "Make room", errno.EFBIG: "Raise the file-size limit"}
EXAMPLE_TRIAL = 0  # the trial of each setting whose geometry goes to examples.csv
EXAMPLE_SETTINGS = 100  # the settings (first in grid order) that record one; a larger grid's others record none
JOB_FAILURES = {"crash": Failure.CRASH, "wall_timeout": Failure.WALL_TIMEOUT, "error": Failure.ERROR}
ERRORED = frozenset(f.value for f in JOB_FAILURES.values())  # reasons that mean dgrasp failed, not the grasp


REACH_CHUNK = 50  # reach checks per job: the arm's IK solver is built once a job


def check_feasible(points: Sequence[GridPoint], workers: int | None = None, source: str = "spec") -> None:
    """Before any trial runs: each point's path must come within the arm's reach. Raises SpecError naming the
    first point (in grid order) that does not."""
    distinct = {}
    for point in points:
        distinct.setdefault(sections_json(point.spec, "reach"), point)
    todo = list(distinct.values())
    per_job = max(1, min(REACH_CHUNK, -(-len(todo) // max(1, workers or runner.default_workers()))))
    chunks = [todo[i : i + per_job] for i in range(0, len(todo), per_job)]
    jobs = [runner.Job(str(i), _reach_job, tuple(p.spec.model_dump_json() for p in c)) for i, c in enumerate(chunks)]
    for result, chunk in zip(runner.run_jobs(jobs, workers=workers), chunks, strict=True):
        if not result.ok:
            raise RuntimeError(f"reach check failed: {result.error}\n{result.detail}")
        for (reachable, detail), point in zip(result.value, chunk, strict=True):
            if not reachable:
                where = point.label() if point.values else ""
                key, _, why = detail.partition(": ") if detail.startswith("arm.pregrasp: ") else ("path", "", detail)
                raise SpecError(source if not where else f"--grid {where}", key, why)


def _reach_job(*spec_jsons: str) -> list[tuple[bool, str]]:
    from dgrasp.sim.reach import path_reaches

    return path_reaches([ExperimentSpec.model_validate_json(s) for s in spec_jsons])


def _trial_job(spec_json: str, trial: int, example: bool | None = None) -> dict:
    """One trial in a worker: its row, and its geometry if `example` (default: trial EXAMPLE_TRIAL)."""
    from dgrasp.trial.run import run_trial

    example = trial == EXAMPLE_TRIAL if example is None else example
    result = run_trial(ExperimentSpec.model_validate_json(spec_json), trial, example=example)
    return {"row": result.row(), "example": result.example}


def _failed_row(point: GridPoint, trial: int, reason: Failure, detail: str) -> dict:
    """The trials.csv row of a trial whose job failed (dgrasp's failure, not the grasp's)."""
    from dgrasp.trial.recorder import failed_result

    return failed_result(point.spec, trial, reason, detail).row()


def convergence_warnings(points: Sequence[GridPoint]) -> list[str]:
    """One line per distinct setting whose predictor can never converge (printed before any trial runs)."""
    from dgrasp.predict.configure import convergence_key, convergence_warning

    distinct = {convergence_key(p.spec): p.spec for p in points}  # one check per setting the predictor tells apart
    return list(dict.fromkeys(w for spec in distinct.values() if (w := convergence_warning(spec))))


def run_batch(
    points: Sequence[GridPoint],
    trials: int,
    journal: journal.Journal | None = None,
    done: set | None = None,
    workers: int | None = None,
    backend: str = "local",
    scheduler: str | None = None,
    progress=None,
    on_record=None,
    timeout: float | None = None,
) -> list[dict]:
    """Run every (point, trial) not in `done` ("config:trial" keys); journal and return the new records. The
    t_pose tables are loaded (or built) first."""
    cache.prepare_tables([p.spec for p in points], workers)
    done = done or set()
    jobs, where = [], {}
    for index, point in enumerate(points):
        spec_json = point.spec.model_dump_json()
        no_example = () if index < EXAMPLE_SETTINGS else (False,)  # a big grid's geometry would outweigh its rows
        for trial in range(trials):
            key = f"{point.config_hash}:{trial}"
            if key not in done:
                jobs.append(runner.Job(key, _trial_job, (spec_json, trial, *no_example)))
                where[key] = (point, trial)
    timeout = timeout or max(60.0, 5 * max(p.spec.sim.max_sim_s for p in points))
    records = []
    for result in runner.iter_jobs(jobs, workers, progress, timeout, backend, scheduler):
        point, trial = where[result.key]
        record = _record(point, trial, result)
        if journal is not None and not journal.append(record):
            note(f"trial {trial} of setting {point.config_hash} is in the journal already; not recorded twice")
            continue
        records.append(record)
        if on_record is not None:
            on_record(record)
    return records


def _record(point: GridPoint, trial: int, result: runner.JobResult) -> dict:
    if result.ok:
        row, example = result.value["row"], result.value["example"]
    else:
        reason = JOB_FAILURES.get(result.kind, Failure.ERROR)
        row, example = _failed_row(point, trial, reason, result.error), None
    record = {"config": point.config_hash, "trial": trial, "grid": point.values, "row": row}
    if example:
        record["example"] = example
    return record


# -- a batch into a run folder ----------------------------------------------------------------------------------


@dataclass
class EvalResult:
    """What `evaluate` did: the tables, and whether it was interrupted or every trial it ran errored."""

    trials: pd.DataFrame
    summary: pd.DataFrame
    interrupted: bool = False
    resume_command: str = ""
    wall_s: float = 0.0
    ran: int = 0  # trials run by this invocation
    errored: int = 0  # of which dgrasp failed (crash, wall_timeout, error)
    first_error: str = ""

    @property
    def all_errored(self) -> bool:
        return self.ran > 0 and self.errored == self.ran


@dataclass(frozen=True)
class BatchOptions:
    """How a batch runs: trials per setting, where, and what to do with a folder's finished trials."""

    trials: int
    workers: int | None = None
    backend: str = "local"
    scheduler: str | None = None
    resume: bool = False
    force: bool = False
    argv: tuple[str, ...] = ()  # the command line run.json records
    tier: str | None = None  # the `reproduce` tier that ran the batch (run.json); None for a user's run


@dataclass(frozen=True)
class Batch:
    """A batch that passed every check (`plan`): what `run` runs, and what the checks found on the way."""

    spec: ExperimentSpec
    points: tuple[GridPoint, ...]
    out_dir: Path
    opts: BatchOptions
    prepared: journal.Prepared  # what the folder's journal keeps, as the checks saw it
    warnings: tuple[str, ...] = ()  # settings whose predictor may never converge


def plan(
    spec: ExperimentSpec, points: Sequence[GridPoint], out_dir: Path, opts: BatchOptions, source: str = "spec"
) -> Batch:
    """Validate a batch, each check once and nothing written: inputs, folder, scheduler, tables, reach."""
    out_dir = Path(out_dir)
    prepared = check_inputs(points, out_dir, opts, source)
    check_feasible(points, opts.workers, source)
    return Batch(spec, tuple(points), out_dir, opts, prepared, tuple(convergence_warnings(points)))


def check_inputs(points: Sequence[GridPoint], out_dir: Path, opts: BatchOptions, source: str = "spec"):
    """Every check that writes nothing: output folder (and its lock), scheduler, cameras, table files and cache,
    and what the folder's journal allows (refusals raise). Returns what a run would keep: a journal.Prepared."""
    preflight.check_out_dir(out_dir, "evaluate", opts.force)
    check_free(out_dir)
    preflight.check_scheduler(opts.backend, opts.scheduler)
    for point in points:
        where = source if not point.values else f"--grid {point.label()}"
        preflight.check_camera(point.spec, where)
        preflight.check_controller(point.spec, where)
    cache.check_tables([p.spec for p in points])
    configs = {p.config_hash for p in points}
    return journal.prepare(out_dir, configs, opts.trials, opts.resume, opts.force, write=False)


def run(batch: Batch) -> EvalResult:
    """Run a planned batch into its folder (trials.jsonl, trials.csv, summary.csv, examples.csv, spec.yaml,
    run.json): build the t_pose tables it lacks, take the folder, and decide under its lock what the journal keeps."""
    opts, out_dir, points = batch.opts, batch.out_dir, batch.points
    cache.prepare_tables([p.spec for p in points], opts.workers)
    with runner.interrupt_once() as interrupts:  # from here on, a second Ctrl-C never cuts an ending short
        try:
            with locked_run(out_dir, opts.argv) as lock:
                configs = {p.config_hash for p in points}
                prepared = journal.prepare(out_dir, configs, opts.trials, opts.resume, opts.force)
                for text in prepared.notes:
                    note(text)
                return _run_locked(batch.spec, points, out_dir, opts, prepared.records, interrupts, lock)
        except KeyboardInterrupt:  # before the first trial could start: the folder's trials are as they were
            return EvalResult(pd.DataFrame(), pd.DataFrame(), True, resume_command(opts))


def _run_locked(spec, points, out_dir: Path, opts, previous: list[dict], interrupts, lock) -> EvalResult:
    start = time.perf_counter()
    resolved = with_overrides(spec, [f"evaluate.trials={opts.trials}"], source="--trials")
    run = RunFolder(out_dir, "evaluate", resolved, argv=list(opts.argv)).start()
    grid = [p.values for p in points] if points[0].values else []
    run.info.update(trials=opts.trials, points=len(points), grid=grid, spec_hash=spec_hash(resolved))
    run.info.update(settings=[p.config_hash for p in points], resumed=len(previous), trials_schema=TRIALS_SCHEMA)
    if opts.tier is not None:
        run.info.update(tier=opts.tier)
    tables = LiveTables(points, out_dir, list(previous), lock=lock)
    done = {f"{r['config']}:{r['trial']}" for r in previous}
    interrupted, storage = False, None
    with _pybullet_log(out_dir):
        try:
            tables.refresh(force=True)
            with journal.Journal(out_dir / journal.NAME) as writer:
                with runner.rich_progress("trials", len(points) * opts.trials - len(done)) as progress:
                    run_batch(
                        points,
                        opts.trials,
                        writer,
                        done,
                        opts.workers,
                        opts.backend,
                        opts.scheduler,
                        progress=progress,
                        on_record=tables.add,
                    )
        except KeyboardInterrupt:
            interrupted = True
        except (runner.BackendLost, FolderMoved) as exc:
            storage = exc
        except OSError as exc:
            if not is_storage_error(exc):
                raise
            storage = exc
        with interrupts.deferred():  # a second Ctrl-C never cuts the ending short
            return _finish(run, tables, points, out_dir, opts, start, interrupted, storage)


def _finish(run, tables, points, out_dir: Path, opts: BatchOptions, start: float, interrupted: bool, storage):
    """End a run: the tables from the journal (the truth: a signal between a journal append and its table update
    must not drop a trial), run.json's status and counts, and the result; a full disk or a lost cluster (`storage`)
    raises StorageError."""
    if storage is None and tables.lock is not None and not tables.lock.held():  # moved after the last rewrite
        storage = FolderMoved(out_dir, tables.lock.moved_to())
    if isinstance(storage, FolderMoved):  # the run ends where its folder is now, never in the one at its old path
        if storage.where is None:
            raise StorageError(f"{storage}; its finished trials went with it")
        out_dir = run.path = tables.out_dir = storage.where
        tables.lock = None
    records = journal.scan(out_dir / journal.NAME, {p.config_hash for p in points}, opts.trials).records
    tables.records = list(records)
    try:
        frame, summary = tables.refresh(force=True)
    except OSError as exc:
        if not is_storage_error(exc):
            raise
        storage = storage or exc
        frame = trials_frame(tables.records, points)
        summary = summary_frame(frame, points)
    result = _result(frame, summary, tables.new, interrupted, opts)
    result.wall_s = time.perf_counter() - start
    errored = int(frame["failure_reason"].isin(ERRORED).sum()) if len(frame) else 0
    counts = {"finished": len(frame), "errored": errored}
    if storage is not None:  # the disk or the cluster failed the run: say what is kept and how to go on
        if isinstance(storage, runner.BackendLost):
            error, why, fix = f"backend: {storage}", str(storage), "Start the scheduler again"
        elif isinstance(storage, FolderMoved):
            error, why, fix = f"moved: {storage}", str(storage), "Resume it where it is now"
            result.resume_command = resume_command(opts, out_dir)
        else:
            where = storage.filename or out_dir
            error, why = f"storage: {where}: {storage.strerror}", f"{where}: {storage.strerror}"
            fix = STORAGE_FIX.get(storage.errno, "Fix the disk")
        try:
            run.finish("failed", **counts, error=error)
            unsaid = ""
        except OSError:
            unsaid = " (run.json could not be updated)"
        raise StorageError(
            f"{why}; the {len(frame)} finished trials are kept in {out_dir / journal.NAME}{unsaid}. "
            f"{fix}, then resume with: {result.resume_command}"
        )
    if interrupted:
        run.finish("interrupted", **counts)
    elif result.all_errored:
        run.finish("failed", **counts, error=f"every trial errored; the first: {result.first_error}")
    else:
        run.finish("ok", **counts)
    return result


def _result(frame, summary, new: list[dict], interrupted: bool, opts: BatchOptions) -> EvalResult:
    errored = [r["row"] for r in new if r["row"]["failure_reason"] in ERRORED]
    first = ""
    if errored:
        reason, detail = errored[0]["failure_reason"], str(errored[0].get("detail", ""))
        first = detail if detail.startswith(f"{reason}:") else f"{reason}: {detail}"
    return EvalResult(frame, summary, interrupted, resume_command(opts), 0.0, len(new), len(errored), first)


def resume_command(opts: BatchOptions, out: Path | None = None) -> str:
    """The command line that resumes this batch: its own, without --force, with --resume (`python -m dgrasp`
    with this interpreter's path), and with `--out out` when the folder is elsewhere now."""
    argv = [a for a in opts.argv if a != "--force"]
    if out is not None:
        argv = [a for i, a in enumerate(argv) if a != "--out" and (i == 0 or argv[i - 1] != "--out")]
        argv += ["--out", str(out)]
    if argv and Path(argv[0]).name == "__main__.py":
        argv = [sys.executable, "-m", "dgrasp", *argv[1:]]
    command = " ".join(shlex.quote(a) for a in argv)
    return command if "--resume" in argv else f"{command} --resume"


@contextlib.contextmanager
def _pybullet_log(out_dir: Path):
    """PyBullet's console output goes to DIR/pybullet.log unless DGRASP_PYBULLET_LOG names another file."""
    user_log = os.environ.get("DGRASP_PYBULLET_LOG")
    os.environ["DGRASP_PYBULLET_LOG"] = user_log or str(out_dir / "pybullet.log")
    try:
        yield
    finally:
        if user_log is None:
            os.environ.pop("DGRASP_PYBULLET_LOG", None)
