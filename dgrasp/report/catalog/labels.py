"""Settings: grid keys, labels that name the run and every key that differs from its base spec, and the
like-for-like classification of each row (the paper's geometry or dgrasp's own)."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

import pandas as pd

from dgrasp.report.catalog.paper_numbers import geometry_differences, layout_differences, sweep_differences
from dgrasp.report.catalog.sources import Source

HORIZON_COLUMN = re.compile(r"^pred_err_h(\d{3})$")  # pred_err_h025 -> 0.25 s ahead
IN_HEAD = ("path.type", "path.speed")  # shown as the path and its speed, not as key=value
NOT_KEYS = ("point", "source")
GEOMETRY_PAPER, GEOMETRY_OWN = "paper", "dgrasp"  # values of the `geometry` and `layout` columns


def grid_keys(frame: pd.DataFrame) -> list[str]:
    """The grid-key columns: between `point` and `trial` (trials.csv) or before `path` (summary.csv)."""
    columns = list(frame.columns)
    if "trial" in columns and "point" in columns:
        return columns[columns.index("point") + 1 : columns.index("trial")]
    return columns[: columns.index("path")] if "path" in columns else []


def value_text(value: Any) -> str:
    """A spec value as a label shows it: floats by %g (0.0005, 0.3, 1), everything else as str."""
    if isinstance(value, float) and math.isfinite(value):
        return f"{value:g}"
    return str(value)


def changed_keys(frame: pd.DataFrame, source: Source | None = None) -> list[str]:
    """The dotted spec keys a setting's label names: the grid keys, then the run's --set keys (not in the head)."""
    keys = [k for k in grid_keys(frame) if k not in (*IN_HEAD, *NOT_KEYS)]
    sets = [k for k, _ in source.run.sets] if source is not None else []
    return keys + [k for k in dict.fromkeys(sets) if k not in keys and k not in IN_HEAD]


def _head(run: str | None, path: str, speed: float | None) -> str:
    """'circular 0.1 m/s' for run 'circular'; 'paper (linear) 0.1 m/s' for run 'paper'; speed None: no speed."""
    if run is None:
        text = path
    elif path in re.split(r"[/_.\-]", run):
        text = run
    else:
        text = f"{run} ({path})"
    return text if speed is None else f"{text} {float(speed):g} m/s"


def setting_labels(
    frame: pd.DataFrame, with_speed: bool = True, source: Source | None = None, exclude: Sequence[str] = ()
) -> pd.Series:
    """One label per row: the run (when `source` is given), path and speed, then `key=value` for every spec key
    that differs from the run's base spec (grid columns, then run.json's --set options), less `exclude`.

    'camera-linear 0.3 m/s, observer.type=camera, observer.noise_std=0'; without `source`: 'linear 0.1 m/s'.
    """
    keys = [k for k in changed_keys(frame, source) if k not in exclude]
    sets = dict(source.run.sets) if source is not None else {}
    run = source.label if source is not None else None

    def label(row) -> str:
        head = _head(run, str(row["path"]), row["speed"] if with_speed else None)
        extra = [f"{k}={value_text(row[k]) if k in row.index else sets[k]}" for k in keys]
        return ", ".join([head, *extra])

    return frame.apply(label, axis=1).astype(str) if len(frame) else pd.Series([], dtype=str)


def row_values(row: pd.Series, keys: Sequence[str]) -> dict[str, Any]:
    """A row's grid values by dotted key, with path.type, path.speed and path.direction from its own columns."""
    values = {k: row[k] for k in keys if k in row.index}
    values["path.type"], values["path.speed"] = row["path"], row["speed"]
    direction = pd.to_numeric(row.get("direction"), errors="coerce")
    if pd.notna(direction):
        values["path.direction"] = float(direction)
    return values


def classify(frame: pd.DataFrame, source: Source | None) -> pd.DataFrame:
    """Columns `geometry` ('paper' or 'dgrasp'), `differences` (from the paper's geometry, '; '-joined) and
    `layout` ('paper' when only the speed differs) for each row of a trials or summary table."""
    keys = grid_keys(frame)
    spec = source.spec if source is not None else None
    absent = source.spec_absent if source is not None else "spec.yaml not recorded"
    cache: dict[tuple, tuple[str, str, str]] = {}

    def one(row) -> tuple[str, str, str]:
        values = row_values(row, keys)
        key = tuple(sorted((k, str(v)) for k, v in values.items()))
        if key not in cache:
            diff = geometry_differences(spec, values, absent)
            layout = GEOMETRY_PAPER if not layout_differences(spec, values, absent) else GEOMETRY_OWN
            cache[key] = (GEOMETRY_PAPER if not diff else GEOMETRY_OWN, "; ".join(diff), layout)
        return cache[key]

    parts = [one(row) for _, row in frame.iterrows()]
    columns = ("geometry", "differences", "layout")
    return pd.DataFrame(parts or None, index=frame.index, columns=columns)


def sweep_geometry(source: Source) -> tuple[str, str]:
    """(GEOMETRY_PAPER or GEOMETRY_OWN, the differences text) of a source's t_pose sweep."""
    if source.tpose is None:
        return GEOMETRY_OWN, "no t_pose sweep"
    diff = sweep_differences(source.spec, source.tpose["y"].astype(float).tolist(), source.spec_absent)
    return (GEOMETRY_PAPER if not diff else GEOMETRY_OWN), "; ".join(diff)


def labelled(source: Source, kind: str) -> pd.DataFrame | None:
    """The source's table of `kind` with columns source, point, setting, family, geometry, differences, layout."""
    frame = getattr(source, kind)
    if frame is None:
        return None
    point = frame["point"] if "point" in frame.columns else pd.Series(range(len(frame)), index=frame.index)
    out = frame.assign(
        source=source.display,
        point=point,
        setting=setting_labels(frame, True, source),
        family=setting_labels(frame, False, source),
    )
    return pd.concat([out, classify(frame, source)], axis=1)


def combine(sources: Sequence[Source], kind: str) -> pd.DataFrame | None:
    """One table of `kind` over all sources (see `labelled` for the columns added), or None when none has one."""
    frames = [f for f in (labelled(s, kind) for s in sources) if f is not None]
    return pd.concat(frames, ignore_index=True) if frames else None


def paper_rows(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows on the paper's geometry (a `combine`d table; a bare CSV has no geometry and gives no rows)."""
    if "geometry" not in frame.columns:
        return frame.iloc[:0]
    return frame[frame["geometry"] == GEOMETRY_PAPER]


def with_settings(frame: pd.DataFrame) -> pd.DataFrame:
    """`frame` with setting/family columns (as `combine` adds them) when it comes straight from one CSV."""
    if "setting" in frame.columns:
        return frame
    return frame.assign(setting=setting_labels(frame), family=setting_labels(frame, False))


def horizon_columns(frame: pd.DataFrame) -> list[tuple[float, str]]:
    """(horizon in s, column) for the pred_err_h* columns, by horizon."""
    found = [(int(m.group(1)) / 100, c) for c in frame.columns if (m := HORIZON_COLUMN.match(c))]
    return sorted(found)
