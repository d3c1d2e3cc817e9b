"""The run folders of the commands that measure without trials: `sweep-tpose` (tpose.csv, tpose.json) and `trace`
(trace.csv), each with spec.yaml and run.json."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from dgrasp.files import atomic_write_csv
from dgrasp.jobs import rich_progress
from dgrasp.runs.folders import RunFolder
from dgrasp.spec import ExperimentSpec
from dgrasp.tpose import checks, sweep
from dgrasp.tpose.cache import write_table
from dgrasp.trial import trace


class UnusableTable(ValueError):
    """A sweep measured a table that dgrasp's own check refuses (dgrasp.tpose.checks.line_points, e.g. no point
    reachable): tpose.csv is not written and run.json ends `failed` with the reason."""


def sweep_to_folder(
    spec: ExperimentSpec, ys: np.ndarray, out_dir: Path, workers: int | None = None, tier: str | None = None
) -> pd.DataFrame:
    """The `sweep-tpose` command: measure t_pose at each y (m) and write tpose.csv, tpose.json, spec.yaml and
    run.json (with the `reproduce` tier that ran it, if one did). A table that fails dgrasp's own check (the one
    every table passes before a planner reads it) is not written: UnusableTable, run.json `failed`."""
    run = RunFolder(out_dir, "sweep-tpose", spec).start()
    try:
        with rich_progress("t_pose sweep", len(ys)) as progress:
            frame = sweep.run_sweep(spec, ys, workers=workers, progress=progress)
        try:
            checks.line_points(frame, spec.scene.table_y, checks.max_t_pose(sweep.table_key(spec)))
        except ValueError as exc:
            raise UnusableTable(
                f"{run.path / 'tpose.csv'}: not written: the measured table fails dgrasp's check ({exc})"
            ) from None
        write_table(run.path / "tpose.csv", frame, sweep.table_key(spec))
    except BaseException as exc:
        why = str(exc) if isinstance(exc, UnusableTable) else repr(exc)
        run.finish("interrupted" if isinstance(exc, KeyboardInterrupt) else "failed", error=why)
        raise
    run.finish("ok", points=len(frame), **({"tier": tier} if tier else {}))
    return frame


def trace_to_folder(spec: ExperimentSpec, duration: float, out_dir: Path) -> pd.DataFrame:
    """The `trace` command: the object's motion for `duration` sim seconds, written to trace.csv."""
    run = RunFolder(out_dir, "trace", spec).start()
    frame = trace.trace(spec, duration)
    atomic_write_csv(Path(out_dir) / "trace.csv", frame)
    run.finish("ok", rows=len(frame), duration=duration)
    return frame
