"""Many trials: grids of settings, parallel execution, resume, trials.csv and summary.csv.

Every finished trial is appended at once to DIR/trials.jsonl (flushed and fsynced), keyed by the hash of its
resolved setting and its index, so an interrupted run loses nothing and `--resume` skips what is done.
trials.csv and summary.csv are rewritten atomically as the run goes and at the end.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import shlex
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from dgrasp import runner
from dgrasp.catalog.stats import wilson_interval
from dgrasp.results import RunFolder, atomic_write_csv, atomic_write_text
from dgrasp.spec import ExperimentSpec, SpecError, check_optional_extras, parse_yaml, with_overrides

REFRESH_S = 2.0  # rewrite the CSVs at most this often while running (s)


@dataclass(frozen=True)
class GridPoint:
    """One setting of a batch: the resolved spec and the grid assignments that made it."""

    spec: ExperimentSpec
    values: dict = field(default_factory=dict)

    @property
    def config_hash(self) -> str:
        data = self.spec.model_dump(mode="json", exclude={"evaluate": {"trials"}})
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:12]


def grid_points(spec: ExperimentSpec, grid: Sequence[str]) -> list[GridPoint]:
    """The cross product of `--grid KEY=V1,V2,...` options over `spec` (one point when there is no grid)."""
    axes: list[tuple[str, list]] = []
    for option in grid:
        key, sep, raw = option.partition("=")
        key = key.strip()
        source = f"--grid {option}"
        if not sep or not key or not raw.strip():
            raise SpecError(source, key, "expected KEY=V1,V2,... e.g. path.speed=0.1,0.2")
        if any(key == k for k, _ in axes):
            raise SpecError(source, key, "given twice")
        values = [parse_yaml(v, source) for v in raw.split(",")]
        axes.append((key, values))
    points = []
    for combo in itertools.product(*(values for _, values in axes)):
        assignments = {key: value for (key, _), value in zip(axes, combo, strict=True)}
        text = [f"{k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in assignments.items()]
        source = "--grid " + " ".join(text) if text else "spec"
        point = with_overrides(spec, text, source=source) if text else spec
        check_optional_extras(point, source)
        points.append(GridPoint(point, assignments))
    return points


def check_feasible(points: Sequence[GridPoint], workers: int | None = None) -> None:
    """Before any trial runs: each point's path must come within the arm's reach. Raises SpecError."""
    distinct = {}
    for point in points:
        distinct.setdefault(
            point.spec.model_dump_json(include={"robot", "scene", "arm", "object", "path", "planner"}), point
        )
    jobs = [runner.Job(str(i), _reach_job, (p.spec.model_dump_json(),)) for i, p in enumerate(distinct.values())]
    for result, point in zip(runner.run_jobs(jobs, workers=workers), distinct.values(), strict=True):
        if not result.ok:
            raise RuntimeError(f"reach check failed: {result.error}\n{result.detail}")
        reachable, detail = result.value
        if not reachable:
            where = " ".join(f"{k}={v}" for k, v in point.values.items())
            raise SpecError("spec" if not where else f"--grid {where}", "path", detail)


def convergence_warnings(points: Sequence[GridPoint]) -> list[str]:
    """One line per distinct setting whose predictor can never converge (printed before any trial runs)."""
    from dgrasp.predict.setup import convergence_warning

    return list(dict.fromkeys(w for p in points if (w := convergence_warning(p.spec))))


def _reach_job(spec_json: str) -> tuple[bool, str]:
    from dgrasp.sim.reach import path_reach

    return path_reach(ExperimentSpec.model_validate_json(spec_json))


EXAMPLE_TRIAL = 0  # the trial of each setting whose geometry goes to examples.csv


def _trial_job(spec_json: str, trial: int) -> dict:
    from dgrasp.trial import run_trial

    result = run_trial(ExperimentSpec.model_validate_json(spec_json), trial, example=trial == EXAMPLE_TRIAL)
    return {"row": result.row(), "example": result.example}


def _failed_row(point: GridPoint, trial: int, reason: str, detail: str) -> dict:
    from dgrasp.failures import Failure
    from dgrasp.metrics import failed_result

    return failed_result(point.spec, trial, Failure(reason), detail).row()


# -- the journal (trials.jsonl) -------------------------------------------------------------------------------


def read_journal(path: Path) -> list[dict]:
    """Finished trials from a journal; a truncated or corrupt last line is ignored."""
    if not path.is_file():
        return []
    records = []
    lines = path.read_bytes().split(b"\n")
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            if i < len(lines) - 2:
                raise ValueError(f"{path}: line {i + 1} is corrupt (not the last line)") from None
    return records


class Journal:
    def __init__(self, path: Path):
        self.path = path
        self._fh = None

    def open(self) -> Journal:
        if self.path.is_file():
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):  # drop a truncated last line before appending
                keep = data[: data.rfind(b"\n") + 1]
                atomic_write_text(self.path, keep.decode())
        self._fh = open(self.path, "a", encoding="utf-8")
        return self

    def append(self, record: dict) -> None:
        self._fh.write(json.dumps(record, default=_json_default) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


# -- tables ---------------------------------------------------------------------------------------------------


def trials_frame(records: list[dict], points: Sequence[GridPoint]) -> pd.DataFrame:
    """trials.csv: one row per trial, sorted by setting (grid order) and trial; grid keys as leading columns."""
    order = {p.config_hash: i for i, p in enumerate(points)}
    grid_keys = list(points[0].values) if points else []
    rows = []
    for r in records:
        if r["config"] not in order:
            continue
        rows.append({"point": order[r["config"]], **{k: r["grid"].get(k) for k in grid_keys}, **r["row"]})
    if not rows:
        return pd.DataFrame()
    frame = pd.DataFrame(rows).drop_duplicates(["point", "trial"], keep="last")
    frame = frame.sort_values(["point", "trial"], kind="stable").reset_index(drop=True)
    return frame


EXAMPLE_COLUMNS = ["point", "trial", "kind", "t", "x", "y", "feasible"]


def examples_frame(records: list[dict], points: Sequence[GridPoint]) -> pd.DataFrame:
    """examples.csv: the geometry of one trial per setting (for the top-down plot)."""
    order = {p.config_hash: i for i, p in enumerate(points)}
    rows = [
        (order[r["config"]], r["trial"], *item)
        for r in records
        if r.get("example") and r["config"] in order
        for item in r["example"]
    ]
    frame = pd.DataFrame(rows, columns=EXAMPLE_COLUMNS)
    return frame.sort_values(["point", "trial"], kind="stable").reset_index(drop=True)


def summary_frame(trials: pd.DataFrame, points: Sequence[GridPoint]) -> pd.DataFrame:
    """summary.csv: one row per setting."""
    rows = []
    for i, point in enumerate(points):
        t = trials[trials["point"] == i] if len(trials) else trials
        n = len(t)
        ok = t[t["success"].astype(bool)] if n else t
        lo, hi = wilson_interval(len(ok), n)
        failures = t.loc[~t["success"].astype(bool), "failure_reason"].value_counts() if n else pd.Series(dtype=int)
        rows.append(
            {
                **point.values,
                "path": point.spec.path.type,
                "speed": point.spec.path.speed,
                "direction": getattr(point.spec.path, "direction", np.nan),
                "trials": n,
                "successes": len(ok),
                "success_rate": len(ok) / n if n else np.nan,
                "success_low95": lo,
                "success_high95": hi,
                "grasp_time_mean": ok["grasp_time"].mean() if len(ok) else np.nan,
                "grasp_time_std": ok["grasp_time"].std(ddof=1) if len(ok) > 1 else np.nan,
                "pred_error_mean": t["pred_error"].mean() if n else np.nan,
                "t_converged_mean": t["t_converged"].mean() if n else np.nan,
                "sim_s_total": t["sim_s"].sum() if n else np.nan,
                "wall_s_total": t["wall_s"].sum() if n else np.nan,
                "failures": "; ".join(f"{k}: {v}" for k, v in failures.items()),
                "config": point.config_hash,
            }
        )
    return pd.DataFrame(rows)


# -- running --------------------------------------------------------------------------------------------------


@dataclass
class EvalResult:
    trials: pd.DataFrame
    summary: pd.DataFrame
    interrupted: bool = False
    resume_command: str = ""
    wall_s: float = 0.0


def run_batch(
    points: Sequence[GridPoint],
    trials: int,
    journal: Journal | None = None,
    done: set | None = None,
    workers: int | None = None,
    backend: str = "local",
    scheduler: str | None = None,
    progress=None,
    on_record=None,
    timeout: float | None = None,
) -> list[dict]:
    """Run every (point, trial) not in `done`; journal and return the new records."""
    from dgrasp.sweep import tpose_table
    from dgrasp.tpose_plane import tpose_plane, uses_plane

    sections = {"robot", "sim", "scene", "arm", "object", "planner"}
    for spec in {p.spec.model_dump_json(include=sections) + str(uses_plane(p.spec)): p.spec for p in points}.values():
        (tpose_plane if uses_plane(spec) else tpose_table)(spec, workers=workers)
    done = done or set()
    jobs, where = [], {}
    for point in points:
        spec_json = point.spec.model_dump_json()
        for trial in range(trials):
            key = f"{point.config_hash}:{trial}"
            if key in done:
                continue
            jobs.append(runner.Job(key, _trial_job, (spec_json, trial)))
            where[key] = (point, trial)
    timeout = timeout or max(60.0, 5 * max(p.spec.sim.max_sim_s for p in points))
    records = []
    for result in runner.iter_jobs(jobs, workers, progress, timeout, backend, scheduler):
        point, trial = where[result.key]
        example = None
        if result.ok:
            row, example = result.value["row"], result.value["example"]
        else:
            reason = (
                "crash"
                if result.error.startswith("crash")
                else ("wall_timeout" if result.error.startswith("timeout") else "error")
            )
            row = _failed_row(point, trial, reason, result.error)
        record = {"config": point.config_hash, "trial": trial, "grid": point.values, "row": row}
        if example:
            record["example"] = example
        if journal is not None:
            journal.append(record)
        records.append(record)
        if on_record is not None:
            on_record(record)
    return records


def run_to_folder(
    spec: ExperimentSpec,
    points: Sequence[GridPoint],
    out_dir: Path,
    trials: int,
    workers: int | None = None,
    backend: str = "local",
    scheduler: str | None = None,
    resume: bool = False,
    argv: Sequence[str] = (),
) -> EvalResult:
    """The `evaluate` command: run the batch into DIR (trials.jsonl, trials.csv, summary.csv, spec.yaml, run.json)."""
    start = time.perf_counter()
    out_dir = Path(out_dir)
    journal_path = out_dir / "trials.jsonl"
    previous = read_journal(journal_path) if resume else []
    if not resume and journal_path.exists():
        journal_path.unlink()
    done = {f"{r['config']}:{r['trial']}" for r in previous}
    user_log = os.environ.get("DGRASP_PYBULLET_LOG")
    os.environ["DGRASP_PYBULLET_LOG"] = user_log or str(out_dir / "pybullet.log")
    run = RunFolder(out_dir, "evaluate", spec, argv=list(argv)).start()
    run.info.update(trials=trials, points=len(points), grid=[p.values for p in points] if points[0].values else [])
    journal = Journal(journal_path).open()
    all_records = list(previous)
    last = [0.0]

    def refresh(force: bool = False) -> tuple[pd.DataFrame, pd.DataFrame]:
        now = time.perf_counter()
        if not force and now - last[0] < REFRESH_S:
            return None, None
        last[0] = now
        frame = trials_frame(all_records, points)
        summary = summary_frame(frame, points)
        atomic_write_csv(out_dir / "trials.csv", frame)
        atomic_write_csv(out_dir / "summary.csv", summary)
        atomic_write_csv(out_dir / "examples.csv", examples_frame(all_records, points))
        return frame, summary

    def on_record(record: dict) -> None:
        all_records.append(record)
        refresh()

    interrupted = False
    try:
        with runner.rich_progress("trials", len(points) * trials - len(done)) as progress:
            run_batch(points, trials, journal, done, workers, backend, scheduler, progress, on_record)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        journal.close()
        if user_log is None:
            os.environ.pop("DGRASP_PYBULLET_LOG", None)
    frame, summary = refresh(force=True)
    status = "interrupted" if interrupted else "ok"
    run.finish(status, finished=len(frame))
    command = " ".join(shlex.quote(a) for a in argv)
    if interrupted and "--resume" not in argv:
        command += " --resume"
    return EvalResult(frame, summary, interrupted, command, time.perf_counter() - start)


def summary_text(summary: pd.DataFrame) -> str:
    """The summary table for stdout."""
    cols = [
        c
        for c in summary.columns
        if c
        not in (
            "config",
            "sim_s_total",
            "wall_s_total",
            "success_low95",
            "success_high95",
            "t_converged_mean",
            "direction",
        )
    ]
    view = summary[cols].copy()
    view.insert(
        view.columns.get_loc("success_rate") + 1,
        "95% CI",
        [f"[{lo:.2f}, {hi:.2f}]" for lo, hi in zip(summary["success_low95"], summary["success_high95"], strict=True)],
    )
    return view.to_string(index=False, float_format=lambda v: f"{v:.3f}")
