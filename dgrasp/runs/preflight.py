"""Checks made before a run folder is touched: the output folder, the t_pose cache and table files, the Dask
scheduler and the camera. Each failure is one line (InputError, or SpecError for a spec key) and writes nothing.
"""

from __future__ import annotations

import importlib.util
import json
import os
import socket
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from dgrasp.errors import InputError
from dgrasp.spec import ExperimentSpec, SpecError

# Files a run folder may hold; each must be a file (or absent), or the run would fail at its first write.
RUN_FILES = (
    "trials.jsonl",
    "trials.csv",
    "summary.csv",
    "examples.csv",
    "spec.yaml",
    "run.json",
    "pybullet.log",
    "run.lock",
    "tpose.csv",
    "tpose.json",
    "trace.csv",
)
SCHEDULER_TIMEOUT_S = 5.0
DASK_PORT = 8786


def out_path(text: str | None, option: str = "--out") -> Path | None:
    """The path of an --out option; an empty one is an error (it would mean the current folder)."""
    if text is None:
        return None
    if not text.strip():
        raise InputError(f"{option} {text!r}: an empty path; name a folder (use . for the current one)")
    return Path(text)


def writable_parent(path: Path, option: str) -> Path:
    """The nearest existing folder at or above `path`; raises InputError if it is not a writable folder."""
    for parent in (path, *path.parents):
        if parent.exists():
            break
    if not parent.is_dir():
        raise InputError(f"{option} {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: {parent} is not writable")
    return parent


def check_out_dir(path: Path, command: str | None = None, force: bool = False, option: str = "--out") -> None:
    """The run folder can be created (or is a folder) and written, none of its files is a folder, and it is not
    another command's run folder (its spec.yaml and run.json would be overwritten) unless `force`."""
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is not a directory")
    writable_parent(path, option)
    for name in RUN_FILES:
        f = path / name
        if f.exists() and not f.is_file():
            raise InputError(f"{option} {path}: {f} exists and is not a file")
    other = _run_command(path)
    if command is not None and other not in (None, command) and not force:
        hint = "; --force to reuse it" if command == "evaluate" else ""
        raise InputError(f"{option} {path}: holds a `{other}` run; choose another folder{hint}")


def _run_command(path: Path) -> str | None:
    """The command of the run recorded in DIR/run.json, or None."""
    try:
        info = json.loads((path / "run.json").read_text())
    except (OSError, ValueError):
        return None
    return info.get("command") if isinstance(info, dict) else None


def use_cache(cli_value: Path | None) -> Path:
    """The t_pose cache folder: --cache (exported as DGRASP_CACHE for the workers), $DGRASP_CACHE, or
    ~/.cache/dgrasp. Raises InputError when it exists and is not a folder."""
    from dgrasp.tpose.sweep import cache_dir

    if cli_value is not None:
        os.environ["DGRASP_CACHE"] = str(Path(cli_value).expanduser().absolute())
    root = cache_dir()
    source = "--cache" if cli_value is not None else ("DGRASP_CACHE" if os.environ.get("DGRASP_CACHE") else "cache")
    for path in (root, root / "tpose"):
        if path.exists() and not path.is_dir():
            raise InputError(f"{source} {root}: {path} is a file, not a folder")
    return root


def check_scheduler(backend: str, scheduler: str | None, timeout: float = SCHEDULER_TIMEOUT_S) -> None:
    """--backend dask needs the dask extra; a --scheduler must answer on its TCP port within `timeout` s."""
    if backend != "dask":
        if scheduler:
            raise InputError(f"--scheduler {scheduler}: only with --backend dask")
        return
    if importlib.util.find_spec("distributed") is None:
        raise InputError('--backend dask: needs the dask extra: pip install -e ".[dask]"')
    if not scheduler:
        return
    scheme, _, rest = scheduler.rpartition("://")
    if scheme not in ("", "tcp", "tls"):
        return  # another protocol (ucx, inproc): Dask checks it
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit():
        host, port = rest, str(DASK_PORT)
    host = host.strip("[]")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except (OSError, ValueError) as exc:
        why = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers at {host}:{port} ({why})") from None


def check_camera(spec: ExperimentSpec, source: str) -> None:
    """A camera observer must look somewhere: eye ≠ target and not straight along its up axis."""
    if spec.observer.type != "camera":
        return
    from dgrasp.sim.camera import camera_pose

    pose = camera_pose(spec.observer)
    d = np.subtract(pose.target, pose.eye)
    if np.linalg.norm(d) < 1e-6:
        raise SpecError(source, "observer.eye", f"equals observer.target {pose.target}: the camera would see nothing")
    if np.linalg.norm(np.cross(d, pose.up)) < 1e-6 * np.linalg.norm(d):
        raise SpecError(
            source, "observer.eye", f"{pose.eye} looks straight along the camera's up axis {pose.up}; move it sideways"
        )


def table_specs(points: Sequence) -> list[ExperimentSpec]:
    """One spec per distinct t_pose table of a batch's points."""
    from dgrasp.tpose.sweep import table_key

    distinct: dict[str, ExperimentSpec] = {}
    for point in points:
        spec = point.spec if hasattr(point, "spec") else point
        distinct.setdefault(repr(sorted(table_key(spec).items())) + spec.planner.tpose_table, spec)
    return list(distinct.values())


def check_tables(points: Sequence) -> list[Path]:
    """Check every table file a batch names (SpecError) and that the cache can take the tables still to build;
    returns the cache files to build."""
    from dgrasp.tpose.sweep import cached_path, load_table, table_key

    missing = []
    for spec in table_specs(points):
        if spec.planner.tpose_table != "auto":
            load_table(Path(spec.planner.tpose_table), table_key(spec))
        elif not cached_path(spec).is_file():
            missing.append(cached_path(spec))
    if missing:
        writable_parent(missing[0].parent, "cache")
    return missing


def prepare_tables(points: Sequence, workers: int | None = None) -> None:
    """Load (or build into the cache) every t_pose table of a batch, before its run folder exists: the line table,
    or the t_pose plane of a belt at any pose (dgrasp.tpose.plane)."""
    from dgrasp.jobs import rich_progress
    from dgrasp.tpose.plane import plane_key, tpose_plane, uses_plane
    from dgrasp.tpose.sweep import cached_path, tpose_table

    specs = [p.spec if hasattr(p, "spec") else p for p in points]
    planes = {repr(sorted(plane_key(s).items())): s for s in specs if uses_plane(s)}
    for spec in planes.values():
        tpose_plane(spec, workers=workers)
    for spec in table_specs([s for s in specs if not uses_plane(s)]):
        if spec.planner.tpose_table == "auto" and not cached_path(spec).is_file():
            with rich_progress(f"t_pose table for {spec.robot} (cached)", 0) as bar:
                tpose_table(spec, workers=workers, progress=bar)
        else:
            tpose_table(spec, workers=workers)
