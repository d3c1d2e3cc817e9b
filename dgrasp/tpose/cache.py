"""Where the planner's t_pose tables come from: a file named by `planner.tpose_table` (checked against the spec),
or a table measured once and kept in the cache folder under its key (`$DGRASP_CACHE/tpose/`, default
`~/.cache/dgrasp/tpose/`): `tpose-<key>.csv` along the pre-grasp line, `plane-<key>.csv` over the table plane, each
with its key (`.json`). Every table passes dgrasp.tpose.checks before a planner reads it: a cached table that fails
(damaged, truncated, edited) is reported in one line and measured again; a named file that fails is refused.

`table_for(spec)` is what a trial reads; `check_tables` and `prepare_tables` are what a batch does before its run
folder exists (check every table file it names, then build what is missing, in worker processes).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from dgrasp.errors import first_line, note
from dgrasp.files import atomic_write_csv, atomic_write_json, atomic_write_text, writable_parent
from dgrasp.spec import ExperimentSpec, SpecError, load_spec, spec_to_yaml
from dgrasp.tpose import checks, sweep
from dgrasp.tpose import plane as planes
from dgrasp.tpose.lookup import TPosePlane, TPoseTable


def cache_dir() -> Path:
    """Where auto-built t_pose tables are kept: $DGRASP_CACHE (what --cache sets), else ~/.cache/dgrasp."""
    root = os.environ.get("DGRASP_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "dgrasp"


def key_hash(key: dict) -> str:
    """16 hex digits of the SHA-256 of a table's key."""
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]


def cached_path(spec: ExperimentSpec) -> Path:
    """The cache file of the auto-built table for `spec`: its plane or its line table (it may not exist yet)."""
    return plane_path(spec) if planes.uses_plane(spec) else line_path(spec)


def line_path(spec: ExperimentSpec) -> Path:
    """The cache file of `spec`'s auto-built t_pose(y) line table: named by its key, and by its y points where a
    narrower table (scene.table_y) clips them (so two specs that differ only there never share a file)."""
    key = sweep.table_key(spec)
    ys = sweep.auto_ys(spec)
    if not np.array_equal(ys, sweep.auto_ys(None)):
        key = {**key, "ys": [float(ys[0]), float(ys[-1]), len(ys)]}
    return cache_dir() / "tpose" / f"tpose-{key_hash(key)}.csv"


def plane_path(spec: ExperimentSpec) -> Path:
    """The cache file of `spec`'s t_pose plane (from the sections the plane depends on: any spec with them)."""
    return cache_dir() / "tpose" / f"plane-{key_hash(planes.plane_key(spec))}.csv"


def table_for(spec: ExperimentSpec, workers: int | None = 1, progress=None) -> TPoseTable | TPosePlane:
    """The table the planner of `spec` reads: its t_pose plane (a belt at any pose) or its line table."""
    if planes.uses_plane(spec):
        return plane(spec, workers, progress)
    return line_table(spec, workers, progress)


# -- the line table ---------------------------------------------------------------------------------------------


def line_table(spec: ExperimentSpec, workers: int | None = 1, progress=None) -> TPoseTable:
    """The planner's t_pose(y) table: the file named by planner.tpose_table (checked), or a cached auto-built one
    (a corrupt cache file is reported and built again)."""
    key = sweep.table_key(spec)
    if spec.planner.tpose_table != "auto":
        return load_table(Path(spec.planner.tpose_table), key, spec.scene.table_y)
    path = line_path(spec)
    if path.is_file():
        try:
            return load_table(path, key, spec.scene.table_y, sweep.auto_ys(spec))
        except SpecError as exc:
            note(f"{path}: a corrupt cached t_pose table ({exc.message}); building it again")
    frame = sweep.run_sweep(spec, sweep.auto_ys(spec), workers=workers, progress=progress)
    write_table(path, frame, key)
    atomic_write_text(path.with_suffix(".spec.yaml"), spec_to_yaml(spec))
    return load_table(path, key, spec.scene.table_y, sweep.auto_ys(spec))


DIGEST = "csv_sha256"  # the key file's record of the table's bytes: a table edited after it was measured shows


def write_table(path: Path, frame: pd.DataFrame, key: dict) -> None:
    """Write a table (tpose.csv or plane-*.csv) and its key file (.json beside it) with the digest of its bytes."""
    atomic_write_csv(path, frame)
    atomic_write_json(path.with_suffix(".json"), {**key, DIGEST: _sha256(path)})


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_digest(path: Path) -> None:
    """Raise SpecError if the key file beside `path` records a digest its bytes no longer have (a key file
    without one, from an older dgrasp or written by hand, is taken as it is)."""
    sidecar = path.with_suffix(".json")
    try:
        recorded = json.loads(sidecar.read_text()).get(DIGEST) if sidecar.is_file() else None
    except (ValueError, OSError, UnicodeDecodeError, AttributeError):
        return  # the key check names a damaged key file
    if recorded is not None and recorded != _sha256(path):
        raise SpecError(str(path), "planner.tpose_table", f"changed since it was measured ({DIGEST} in {sidecar.name})")


def load_table(
    path: Path,
    expected_key: dict | None = None,
    y_range: Sequence[float] = (-np.inf, np.inf),
    expected_y: np.ndarray | None = None,
) -> TPoseTable:
    """Read a tpose.csv and check it (dgrasp.tpose.checks.line_points: its y inside `y_range`, or equal to
    `expected_y`); if expected_key is given, the table's key (tpose.json beside it, or the spec.yaml of its run
    folder) must match it. Raises SpecError naming planner.tpose_table."""
    path = Path(path)
    if path.is_dir():
        raise SpecError(str(path), "planner.tpose_table", "is a folder; expected a tpose.csv file")
    if not path.is_file():
        raise SpecError(str(path), "planner.tpose_table", "no such t_pose table file")
    check_digest(path)
    table = _read_table(path, y_range, checks.max_t_pose(expected_key or {}), expected_y)
    if expected_key is not None:
        key = _read_key(path)
        if key is None:
            raise SpecError(
                str(path), "planner.tpose_table", "no tpose.json or spec.yaml beside it to check it against"
            )
        diff = {k: (key.get(k), v) for k, v in expected_key.items() if key.get(k) != v}
        if diff:
            shown = ", ".join(f"{k}: table {a} vs spec {b}" for k, (a, b) in diff.items())
            raise SpecError(str(path), "planner.tpose_table", f"built for another setting ({shown})")
    return TPoseTable(table.y, table.t_pose, expected_key or {})


def _read_table(path: Path, y_range: Sequence[float], max_t: float, expected_y: np.ndarray | None) -> TPoseTable:
    """The (y, t_pose) points of a tpose.csv, checked (dgrasp.tpose.checks.line_points)."""
    try:
        frame = pd.read_csv(path)
        y, t = checks.line_points(frame, y_range, max_t, expected_y)
    except UNREADABLE as exc:
        raise _unusable(path, "tpose.csv", exc) from None
    return TPoseTable.from_points(y, t)


UNREADABLE = (ValueError, OSError, UnicodeDecodeError, pd.errors.ParserError)  # a table file that is no table


def _unusable(path: Path, what: str, exc: Exception) -> SpecError:
    """The refusal of a table file that cannot be read or fails its check (`what`: tpose.csv, t_pose plane)."""
    why = first_line(exc) if isinstance(exc, ValueError) else type(exc).__name__
    return SpecError(str(path), "planner.tpose_table", f"not a usable {what} ({why})")


def _read_key(path: Path) -> dict | None:
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        try:
            key = json.loads(sidecar.read_text())
        except (ValueError, OSError, UnicodeDecodeError):
            raise SpecError(str(sidecar), "planner.tpose_table", "not a valid tpose.json") from None
        if not isinstance(key, dict):
            raise SpecError(str(sidecar), "planner.tpose_table", "not a valid tpose.json")
        return key
    spec_file = path.parent / "spec.yaml"
    if spec_file.is_file():
        return sweep.table_key(load_spec(spec_file))
    return None


# -- the plane --------------------------------------------------------------------------------------------------


def plane(spec: ExperimentSpec, workers: int | None = 1, progress=None) -> TPosePlane:
    """The planner's t_pose plane for `spec`: a cached one, or built and cached (cache_dir()/tpose/plane-*.csv)."""
    if spec.planner.tpose_table != "auto":
        raise SpecError("spec", "planner.tpose_table", "a t_pose file is a line table; a plane is always built (auto)")
    key = planes.plane_key(spec)
    path = plane_path(spec)
    if path.is_file():
        try:
            return read_plane(path, spec)
        except SpecError as exc:
            note(f"{path}: a corrupt cached t_pose plane ({exc.message}); building it again")
    built = planes.build_plane(spec, workers, progress)
    write_table(path, planes.to_frame(built), key)
    return built


def read_plane(path: Path, spec: ExperimentSpec) -> TPosePlane:
    """A plane-*.csv, checked against the grid of `spec` (dgrasp.tpose.checks.plane_grid). Raises SpecError."""
    check_digest(path)
    try:
        return planes.from_frame(pd.read_csv(path), spec)
    except UNREADABLE as exc:
        raise _unusable(path, "t_pose plane", exc) from None


def _usable_cache(spec: ExperimentSpec) -> bool:
    """Whether the cache holds a table of `spec` that passes its checks (one that fails is built again)."""
    path = cached_path(spec)
    if not path.is_file():
        return False
    try:
        if planes.uses_plane(spec):
            read_plane(path, spec)
        else:
            load_table(path, sweep.table_key(spec), spec.scene.table_y, sweep.auto_ys(spec))
    except SpecError:
        return False
    return True


# -- the tables of a batch ---------------------------------------------------------------------------------------


def distinct_tables(specs: Sequence[ExperimentSpec]) -> list[ExperimentSpec]:
    """One spec per distinct table (line or plane) of a batch's settings."""
    distinct: dict[str, ExperimentSpec] = {}
    for spec in specs:
        key = planes.plane_key(spec) if planes.uses_plane(spec) else sweep.table_key(spec)
        distinct.setdefault(repr(sorted(key.items())) + spec.planner.tpose_table, spec)
    return list(distinct.values())


def check_tables(specs: Sequence[ExperimentSpec]) -> list[Path]:
    """Check every table file a batch names (SpecError) and that the cache can take the tables still to build;
    returns the cache files to build."""
    missing = []
    for spec in distinct_tables(specs):
        if spec.planner.tpose_table != "auto":
            load_table(Path(spec.planner.tpose_table), sweep.table_key(spec), spec.scene.table_y)
        elif not _usable_cache(spec):
            missing.append(cached_path(spec))
    if missing:
        writable_parent(missing[0].parent, "cache")
    return missing


def prepare_tables(specs: Sequence[ExperimentSpec], workers: int | None = None) -> None:
    """Load, or build into the cache, every table of a batch, before its run folder exists (on `workers`)."""
    from dgrasp.jobs import rich_progress

    for spec in distinct_tables(specs):
        if spec.planner.tpose_table == "auto" and not _usable_cache(spec) and not planes.uses_plane(spec):
            with rich_progress(f"t_pose table for {spec.robot} (cached)", 0) as bar:
                table_for(spec, workers=workers, progress=bar)
        else:
            table_for(spec, workers=workers)
