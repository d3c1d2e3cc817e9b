"""Run discovery: every folder holding a results CSV, read with its spec.yaml and run.json into a Source."""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

REQUIRED = {
    "tpose": ("iteration", "y", "t_pose_estimate", "t_pose_actual", "offset", "ik_time_wall", "ik_time_sim"),
    "trials": ("point", "trial", "path", "speed", "success", "failure_reason", "grasp_time"),
    "summary": ("path", "speed", "trials", "successes", "success_rate", "success_low95", "success_high95"),
    "examples": ("point", "trial", "kind", "x", "y", "feasible"),
}
BOOLEAN_COLUMNS = {"tpose": ("reachable",), "trials": ("success",), "examples": ("feasible",)}
SPEC_SUFFIXES = (".yaml", ".yml")
VALUE_OPTIONS = ("--set", "--grid")


class NoResultsError(Exception):
    """A folder given to `plot` or `report` is missing or holds no results."""


@dataclass(frozen=True)
class RunInfo:
    """What run.json says about how a run was made: the command, the base spec file and its --set/--grid options.

    `base_spec` is the spec file named on the command line (None when run.json records none); `sets` the
    `--set KEY=VALUE` pairs as typed; `grids` the `--grid KEY=V1,V2` texts; `tier` the `reproduce` tier that made
    the run (None for a run made by hand).
    """

    command: str | None = None
    base_spec: str | None = None
    sets: tuple[tuple[str, str], ...] = ()
    grids: tuple[str, ...] = ()
    tier: str | None = None

    @property
    def recorded(self) -> bool:
        """True when the command line names the base spec (so --set options are known to be complete)."""
        return self.base_spec is not None


@dataclass(frozen=True, eq=False)
class Source:
    """One run folder's tables (None where the CSV is absent), labelled by its path relative to the given root.

    `spec` is the resolved spec (spec.yaml as a nested mapping, or None) and `run` what run.json records.
    """

    folder: Path
    label: str
    name: str | None = None
    tpose: pd.DataFrame | None = None
    trials: pd.DataFrame | None = None
    summary: pd.DataFrame | None = None
    examples: pd.DataFrame | None = None
    spec: Mapping[str, Any] | None = None
    run: RunInfo = field(default_factory=RunInfo)

    @property
    def display(self) -> str:
        """The run's name in legends and tables: its folder label."""
        return self.label

    @property
    def slug(self) -> str:
        """The label as a file-name part."""
        return re.sub(r"[^A-Za-z0-9._-]+", "-", self.label.replace("/", "_")).strip("-") or "run"


def find_sources(run_dirs: Sequence[str | Path]) -> list[Source]:
    """Every folder under each of `run_dirs` (itself included) that holds a results CSV.

    Raises NoResultsError naming the folder when one does not exist or holds no results anywhere below it.
    """
    sources: list[Source] = []
    seen: set[Path] = set()
    for root in map(Path, run_dirs):
        if not root.is_dir():
            raise NoResultsError(f"{root}: no such folder")
        found = _sources_under(root, prefix_root=len(run_dirs) > 1)
        if not found:
            names = ", ".join(f"{kind}.csv" for kind in REQUIRED)
            raise NoResultsError(f"{root}: no results in it or its subfolders (looked for {names})")
        sources += [s for s in found if s.folder.resolve() not in seen]
        seen.update(s.folder.resolve() for s in found)
    return _unique_labels(sources)


def _sources_under(root: Path, prefix_root: bool) -> list[Source]:
    folders = sorted({p.parent for kind in REQUIRED for p in root.rglob(f"{kind}.csv")})
    out = []
    for folder in folders:
        tables = {kind: read_table(folder / f"{kind}.csv", kind) for kind in REQUIRED}
        if all(t is None for t in tables.values()):
            continue
        rel = folder.relative_to(root).parts
        root_name = root.resolve().name or "run"
        parts = (root_name, *rel) if prefix_root or not rel else rel
        spec = read_spec(folder)
        name = str(spec["name"]) if spec and spec.get("name") else None
        out.append(Source(folder, "/".join(parts), name, spec=spec, run=read_run_info(folder), **tables))
    return out


def _unique_labels(sources: list[Source]) -> list[Source]:
    """Suffix -2, -3, … to labels that repeat (two roots of the same name)."""
    counts: dict[str, int] = {}
    out = []
    for s in sources:
        counts[s.label] = counts.get(s.label, 0) + 1
        n = counts[s.label]
        out.append(s if n == 1 else replace(s, label=f"{s.label}-{n}"))
    return out


def read_spec(folder: Path) -> dict[str, Any] | None:
    """folder/spec.yaml as a nested mapping, or None when absent or unreadable."""
    try:
        data = yaml.safe_load((folder / "spec.yaml").read_text())
    except (OSError, yaml.YAMLError):
        return None
    return data if isinstance(data, dict) else None


def spec_name(folder: Path) -> str | None:
    """The `name:` of folder/spec.yaml, or None."""
    spec = read_spec(folder)
    return str(spec["name"]) if spec and spec.get("name") else None


def read_run_info(folder: Path) -> RunInfo:
    """What folder/run.json records of the command line; an empty RunInfo when it is absent or has no argv."""
    try:
        data = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError):
        return RunInfo()
    if not isinstance(data, dict):
        return RunInfo()
    argv = data.get("argv")
    info = parse_argv(argv) if isinstance(argv, list) else RunInfo()
    command, tier = data.get("command"), data.get("tier")
    info = replace(info, tier=str(tier)) if tier else info
    return replace(info, command=str(command)) if command else info


def parse_argv(argv: Sequence[Any]) -> RunInfo:
    """The base spec, --set pairs and --grid texts of a dgrasp command line (argv[0] is the program)."""
    tokens = [str(t) for t in argv[1:]]
    options: dict[str, list[str]] = {name: [] for name in VALUE_OPTIONS}
    base, i = None, 0
    while i < len(tokens):
        token = tokens[i]
        name, eq, value = token.partition("=")
        if name in VALUE_OPTIONS:
            if not eq:
                i += 1
                value = tokens[i] if i < len(tokens) else ""
            options[name].append(value)
        elif base is None and not token.startswith("-") and token.lower().endswith(SPEC_SUFFIXES):
            base = Path(token).name
        i += 1
    sets = tuple((k.strip(), v.strip()) for k, sep, v in (s.partition("=") for s in options["--set"]) if sep)
    command = tokens[0] if tokens and re.fullmatch(r"[a-z][a-z-]*", tokens[0]) else None
    return RunInfo(command, base, sets, tuple(options["--grid"]))


def read_table(path: Path, kind: str) -> pd.DataFrame | None:
    """A results CSV with its boolean columns as bool, or None when the file is absent or empty.

    Columns beyond REQUIRED[kind] are kept as they are, so newer CSVs with more columns read the same.
    """
    if not path.is_file():
        return None
    try:
        frame = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return None
    if frame.empty:
        return None
    missing = [c for c in REQUIRED[kind] if c not in frame.columns]
    if missing:
        raise NoResultsError(f"{path}: not a {kind}.csv (missing columns: {', '.join(missing)})")
    for column in BOOLEAN_COLUMNS.get(kind, ()):
        if column in frame.columns:
            frame[column] = as_bool(frame[column])
    return frame


def as_bool(values: pd.Series) -> pd.Series:
    """True for True/'True'/'true'/1; False for everything else (including NaN and '')."""
    return values.map(lambda v: str(v).strip().lower() in ("true", "1", "1.0")).astype(bool)
