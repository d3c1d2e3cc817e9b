"""Run discovery: every folder holding a results CSV, read with its spec.yaml and run.json into a Source.

Nothing damaged is used in silence. A results CSV that cannot be read as its kind (not UTF-8 text, cut mid-line,
a row of the wrong width, text where a number belongs, a trials.csv whose count or successes summary.csv
contradicts) raises CorruptFileError naming the file; an empty or header-only one is left out with a note on
stderr. A spec.yaml or run.json that is present but unreadable is noted and marked in Source.damaged, so a report
says "corrupt" where it would say "not recorded".
"""

from __future__ import annotations

import csv
import io
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import pandas as pd

from dgrasp.errors import note

REQUIRED = {
    "tpose": ("iteration", "y", "t_pose_estimate", "t_pose_actual", "offset", "ik_time_wall", "ik_time_sim"),
    "trials": ("point", "trial", "path", "speed", "success", "failure_reason", "grasp_time"),
    "summary": ("path", "speed", "trials", "successes", "success_rate", "success_low95", "success_high95"),
    "examples": ("point", "trial", "kind", "x", "y", "feasible"),
}
BOOLEAN_COLUMNS = {"tpose": ("reachable",), "trials": ("success",), "examples": ("feasible",)}
# Columns that hold text. Every other column holds numbers (blank allowed): a REQUIRED one always, any other one
# where its file has a number in it (so text among numbers is damage); dotted spec keys (grid columns) and the
# top-level spec keys may hold either.
TEXT_COLUMNS = {
    "tpose": ("reason",),
    "trials": ("path", "failure_reason", "detail"),
    "summary": ("path", "config", "failures"),
    "examples": ("kind",),
}
SPEC_KEY_COLUMNS = ("name", "robot", "seed")
BOOLEAN_TEXT = ("true", "false", "1", "0", "1.0", "0.0")
SPEC_SUFFIXES = (".yaml", ".yml")
VALUE_OPTIONS = ("--set", "--grid")


class NoResultsError(Exception):
    """A folder given to `plot` or `report` is missing or holds no results."""


class CorruptFileError(NoResultsError):
    """A results file that is there but cannot be used as what its name says; the message names it."""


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
    damaged: tuple[str, ...] = ()  # spec.yaml, run.json: present but unreadable (a note said why)

    @property
    def spec_absent(self) -> str:
        """Why the source has no spec: "spec.yaml corrupt" or "spec.yaml not recorded"."""
        return "spec.yaml corrupt" if "spec.yaml" in self.damaged else "spec.yaml not recorded"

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
        read = {kind: _read_table(folder / f"{kind}.csv", kind) for kind in REQUIRED}
        tables = {kind: frame for kind, (frame, _) in read.items()}
        check_counts(folder, tables["trials"], tables["summary"])
        for kind, (_, empty) in read.items():
            if empty:
                note(f"{folder / f'{kind}.csv'}: {empty}; left out")
        if all(t is None for t in tables.values()):
            continue
        rel = folder.relative_to(root).parts
        root_name = root.resolve().name or "run"
        parts = (root_name, *rel) if prefix_root or not rel else rel
        spec, spec_problem = _read_spec(folder)
        run, run_problem = _read_run_info(folder)
        damaged = []
        for name, problem, what in (
            ("spec.yaml", spec_problem, "settings"),
            ("run.json", run_problem, "command line"),
        ):
            if problem:
                note(f"{folder / name}: corrupt ({problem}); the run's {what} will show as `{name} corrupt`")
                damaged.append(name)
        name = str(spec["name"]) if spec and spec.get("name") else None
        out.append(Source(folder, "/".join(parts), name, spec=spec, run=run, damaged=tuple(damaged), **tables))
    return out


def check_counts(folder: Path, trials: pd.DataFrame | None, summary: pd.DataFrame | None) -> None:
    """A folder's trials.csv and summary.csv tell the same trials: as many rows as the summary counts, as many
    successes. Raises CorruptFileError naming trials.csv when they do not (a cut, emptied or mixed folder)."""
    path = folder / "trials.csv"
    if summary is None or not path.is_file():
        return
    counted = int(pd.to_numeric(summary["trials"]).sum())
    held = 0 if trials is None else len(trials)
    if held != counted:
        raise CorruptFileError(
            f"{path}: holds {held} trials but {folder / 'summary.csv'} counts {counted}; the run folder is damaged"
        )
    won, said = (0 if trials is None else int(trials["success"].sum())), int(pd.to_numeric(summary["successes"]).sum())
    if won != said:
        raise CorruptFileError(
            f"{path}: holds {won} successes but {folder / 'summary.csv'} counts {said}; the run folder is damaged"
        )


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
    return _read_spec(folder)[0]


def _read_spec(folder: Path) -> tuple[dict[str, Any] | None, str | None]:
    """(folder/spec.yaml as a mapping or None, why it is unreadable or None); an absent file is no problem."""
    from dgrasp.spec import SpecError, read_spec_file

    path = folder / "spec.yaml"
    if not path.exists():
        return None, None
    try:
        return read_spec_file(path), None
    except SpecError as exc:
        return None, exc.message


def spec_name(folder: Path) -> str | None:
    """The `name:` of folder/spec.yaml, or None."""
    spec = read_spec(folder)
    return str(spec["name"]) if spec and spec.get("name") else None


def read_run_info(folder: Path) -> RunInfo:
    """What folder/run.json records of the command line; an empty RunInfo when it is absent or has no argv."""
    return _read_run_info(folder)[0]


def _read_run_info(folder: Path) -> tuple[RunInfo, str | None]:
    """(what folder/run.json records, why it is unreadable or None); an absent file is no problem."""
    path = folder / "run.json"
    if not path.exists():
        return RunInfo(), None
    try:
        data = json.loads(path.read_bytes())
    except OSError as exc:
        return RunInfo(), f"cannot be read: {exc.strerror or exc}"
    except (ValueError, RecursionError) as exc:
        return RunInfo(), f"not valid JSON: {str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__}"
    if not isinstance(data, dict):
        return RunInfo(), f"holds a JSON {type(data).__name__}, not an object"
    argv = data.get("argv")
    info = parse_argv(argv) if isinstance(argv, list) else RunInfo()
    command, tier = data.get("command"), data.get("tier")
    info = replace(info, tier=str(tier)) if tier else info
    return (replace(info, command=str(command)) if command else info), None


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
    """A results CSV with its boolean columns as bool, or None when the file is absent; an empty or header-only
    file is None too, with a note on stderr. Raises CorruptFileError naming the file when it is not a CSV of
    `kind` (see the module docstring).

    Columns beyond REQUIRED[kind] are kept as they are, so newer CSVs with more columns read the same.
    """
    frame, empty = _read_table(path, kind)
    if empty:
        note(f"{path}: {empty}; left out")
    return frame


def _read_table(path: Path, kind: str) -> tuple[pd.DataFrame | None, str | None]:
    """(read_table's frame, why an existing file gave none: "empty" or "a header and no rows")."""
    if not path.exists():
        return None, None
    text = _csv_text(path)
    if not text.strip():
        return None, "empty"
    try:
        frame = pd.read_csv(io.StringIO(text))
    except (pd.errors.ParserError, ValueError) as exc:
        raise CorruptFileError(f"{path}: not a readable CSV ({str(exc).strip().splitlines()[0][:120]})") from None
    missing = [c for c in REQUIRED[kind] if c not in frame.columns]
    if missing:
        raise CorruptFileError(f"{path}: not a {kind}.csv (missing columns: {', '.join(missing)})")
    if frame.empty:
        return None, "a header and no rows"
    _check_values(frame, path, kind)
    for column in BOOLEAN_COLUMNS.get(kind, ()):
        if column in frame.columns:
            frame[column] = as_bool(frame[column])
    return frame, None


def _csv_text(path: Path) -> str:
    """The text of a CSV file whose rows all have the header's width; CorruptFileError naming it otherwise."""
    if not path.is_file():
        raise CorruptFileError(f"{path}: is not a file")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CorruptFileError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    nul = data.find(b"\x00")
    if nul >= 0:
        raise CorruptFileError(f"{path}: holds binary data (a NUL byte at {nul}); not a CSV")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CorruptFileError(f"{path}: not UTF-8 text (byte {exc.start}); not a CSV") from None
    if text.strip() and not text.endswith("\n"):
        raise CorruptFileError(f"{path}: its last line is cut short (no line end); the file is truncated")
    reader = csv.reader(io.StringIO(text), strict=True)
    try:
        header = next(reader, [])
        if len(set(header)) != len(header):
            raise CorruptFileError(f"{path}: line 1: a column name repeats; not a CSV of dgrasp's")
        for row in reader:
            if row and len(row) != len(header):
                raise CorruptFileError(
                    f"{path}: line {reader.line_num}: {len(row)} fields where the header has {len(header)}"
                )
    except csv.Error as exc:
        raise CorruptFileError(f"{path}: line {reader.line_num}: not a readable CSV ({exc})") from None
    return text


def _check_values(frame: pd.DataFrame, path: Path, kind: str) -> None:
    """Numbers where numbers belong and True/False in the boolean columns; CorruptFileError naming the file, the
    column and the line of the first value that is not."""
    for column in frame.columns:
        values = frame[column]
        if column in BOOLEAN_COLUMNS.get(kind, ()):
            text = values.dropna().astype(str).str.strip().str.lower()
            bad = text[~text.isin(BOOLEAN_TEXT)]
            if not bad.empty:
                raise CorruptFileError(_bad_value(path, column, bad.index[0], values, "is not True or False"))
            continue
        if column in TEXT_COLUMNS.get(kind, ()) or column in SPEC_KEY_COLUMNS or "." in column:
            continue
        if pd.api.types.is_numeric_dtype(values) or pd.api.types.is_bool_dtype(values):
            continue
        numbers = pd.to_numeric(values, errors="coerce")
        text = values.notna() & numbers.isna()
        if text.any() and (column in REQUIRED[kind] or numbers.notna().any()):
            raise CorruptFileError(_bad_value(path, column, text.idxmax(), values, "is not a number"))


def _bad_value(path: Path, column: str, index: Any, values: pd.Series, why: str) -> str:
    """`path: line N, column C: 'value' why` (line 1 is the header)."""
    return f"{path}: line {int(index) + 2}, column {column}: {str(values[index])[:40]!r} {why}"


def as_bool(values: pd.Series) -> pd.Series:
    """True for True/'True'/'true'/1; False for everything else (including NaN and '')."""
    return values.map(lambda v: str(v).strip().lower() in ("true", "1", "1.0")).astype(bool)
