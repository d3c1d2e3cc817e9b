"""trials.jsonl, the journal of finished trials: one JSON record a line, appended, flushed and fsynced as each trial
ends, so an interrupted run loses nothing.

A record is {"config": the hash of the setting's resolved spec, "trial": its index, "grid": the grid values,
"row": the trials.csv row, "example": optional geometry, "check": a digest of the rest}. On --resume every line is
checked (fields, types, an edit by hand, the trial index against --trials, duplicates, settings of another spec);
a bad line is an error naming its line number, never a finished trial, and with --force it is dropped (the old
journal is kept as trials.jsonl.bak). An unterminated last line is a write the run did not finish: it is dropped
and that trial runs again.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from dgrasp.errors import InputError
from dgrasp.failures import REASONS
from dgrasp.files import atomic_write_text

NAME = "trials.jsonl"
BACKUP = "trials.jsonl.bak"
RECORD_FIELDS = {"config": str, "trial": int, "grid": dict, "row": dict}
ROW_FIELDS = {"trial": int, "success": bool, "failure_reason": str}


class JournalError(InputError):
    """A journal that cannot be resumed from as it is, or a folder whose finished trials a run would destroy."""


@dataclass(frozen=True)
class Problem:
    """One bad line: its number (1-based), what is wrong, and the kind: corrupt, range, duplicate or foreign."""

    line: int
    why: str
    kind: str
    trial: int | None = None


@dataclass(frozen=True)
class Scan:
    """A journal read against this run's settings (config hashes) and trials per setting."""

    path: Path
    records: tuple[dict, ...]  # the good records, in file order
    problems: tuple[Problem, ...]
    torn: int | None  # line number of an unterminated last line (dropped), or None


@dataclass(frozen=True)
class Prepared:
    """What a run starts from: the finished records it keeps, and the notes to show the user."""

    records: list[dict]
    notes: list[str]


def malformed(obj: object) -> str | None:
    """Why a parsed line is not a journal record, or None when it is one."""
    if not isinstance(obj, dict):
        return f"not a JSON object but {type(obj).__name__}"
    row = obj.get("row")
    for where, fields, data in (("", RECORD_FIELDS, obj), ("row.", ROW_FIELDS, row if isinstance(row, dict) else {})):
        for name, kind in fields.items():
            if name not in data:
                return f"missing {where}{name}"
            value = data[name]
            if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
                return f"{where}{name} is {type(value).__name__} {value!r:.40}, expected {kind.__name__}"
    if row["trial"] != obj["trial"]:
        return f"row.trial {row['trial']} differs from trial {obj['trial']}"
    if row["success"] and row["failure_reason"]:
        return f"a success with failure_reason {row['failure_reason']!r}"
    if not row["success"] and row["failure_reason"] not in REASONS:
        return f"a failure with failure_reason {row['failure_reason']!r} (not one of dgrasp's reasons)"
    if obj.get("example") is not None and not isinstance(obj["example"], list):
        return "example is not a list"
    return None


def scan(path: Path, configs: Collection[str], trials: int) -> Scan:
    """Read and check every line of a journal (missing: empty)."""
    data = path.read_bytes() if path.is_file() else b""
    lines = data.split(b"\n")
    torn = len(lines) if lines[-1].strip() else None  # text after the last newline: an unfinished write
    records, problems, seen = [], [], {}
    for number, raw in enumerate(lines[:-1], 1):
        if not raw.strip():
            continue
        problem, record = _check_line(number, raw, configs, trials, seen)
        if problem is None:
            seen[(record["config"], record["trial"])] = number
            records.append(record)
        else:
            problems.append(problem)
    return Scan(path, tuple(records), tuple(problems), torn)


def _check_line(number: int, raw: bytes, configs: Collection[str], trials: int, seen: dict):
    try:
        obj = json.loads(raw)
    except (json.JSONDecodeError, UnicodeDecodeError):
        return Problem(number, "not valid JSON", "corrupt"), None
    except RecursionError:
        return Problem(number, "not valid JSON (nested too deeply)", "corrupt"), None
    why = malformed(obj)
    if why is not None:
        return Problem(number, why, "corrupt"), None
    if edited(obj):
        return Problem(number, "changed since it was written (its check does not match)", "corrupt"), None
    config, trial = obj["config"], obj["trial"]
    if config not in configs:
        return Problem(number, f"a trial of another spec (setting {config:.12})", "foreign"), None
    if not 0 <= trial < trials:
        return Problem(number, f"trial {trial} is outside 0..{trials - 1}", "range", trial), None
    if (config, trial) in seen:
        why = f"trial {trial} of setting {config:.12} again (first at line {seen[(config, trial)]})"
        return Problem(number, why, "duplicate"), None
    return None, obj


def error(s: Scan, trials: int) -> JournalError:
    """The one-line refusal for a journal with problems (the most useful one first)."""
    more = f"; {len(s.problems)} bad lines in all" if len(s.problems) > 1 else ""
    beyond = [p.trial for p in s.problems if p.kind == "range" and p.trial is not None and p.trial >= trials]
    if beyond:
        first = next(p for p in s.problems if p.kind == "range")
        return JournalError(
            f"{s.path}: line {first.line}: trial {first.trial} is outside 0..{trials - 1} (--trials {trials}); "
            f"the journal holds trials up to {max(beyond)}: resume with --trials {max(beyond) + 1} or more{more}"
        )
    first = s.problems[0]
    fix = (
        "resume with the spec and options of that run, or --force to drop them"
        if first.kind == "foreign"
        else ("repair or remove the line, or --force to drop bad lines")
    )
    return JournalError(f"{s.path}: line {first.line}: {first.why}{more}; {fix}")


def valid_records(path: Path) -> tuple[int, int]:
    """(records, lines) of a journal: how many of its whole, non-blank lines are well-formed records (of any
    setting), and how many such lines it has."""
    lines = [raw for raw in path.read_bytes().split(b"\n")[:-1] if raw.strip()]
    good = 0
    for raw in lines:
        try:
            obj = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
            continue
        good += malformed(obj) is None and not edited(obj)
    return good, len(lines)


def finished(folder: Path) -> int:
    """How many finished trials a folder holds: the journal's well-formed records, else trials.csv's rows."""
    path = folder / NAME
    if path.is_file():
        return valid_records(path)[0]
    return _csv_rows(folder / "trials.csv")


def _csv_rows(csv: Path) -> int:
    """trials.csv's rows (a file with no header or no rows has none; one that cannot be read counts as one, so
    whatever it holds is not overwritten without --force)."""
    if not csv.is_file():
        return 0
    try:
        return len(pd.read_csv(csv))
    except pd.errors.EmptyDataError:
        return 0
    except (ValueError, OSError, pd.errors.ParserError):
        return 1 if csv.stat().st_size else 0


def _refusal(folder: Path, configs: Collection[str], trials: int) -> JournalError | None:
    """Why a plain run (no --resume, no --force) may not start in `folder`, suggesting only what would work."""
    path = folder / NAME
    if not path.is_file():
        n = _csv_rows(folder / "trials.csv")
        if not n:
            return None
        return JournalError(
            f"{n} finished trials in {folder}'s trials.csv, with no journal ({NAME}) to resume from; "
            "--force to start over"
        )
    good, lines = valid_records(path)
    if not lines and not path.read_bytes().strip():
        return None
    if not good:
        lines = max(lines, 1)
        return JournalError(f"{path}: {lines} line{'s' * (lines > 1)}, none a finished trial; --force to start over")
    s = scan(path, configs, trials)
    if not s.problems:
        return JournalError(f"{good} finished trials in {folder}; --resume to continue, --force to start over")
    keep = ", or --resume --force to keep the good ones" if s.records else ""
    return JournalError(
        f"{good} finished trials in {folder}, and the journal cannot be resumed as it is ({error(s, trials)}); "
        f"--force to start over{keep}"
    )


def prepare(folder: Path, configs: Collection[str], trials: int, resume: bool, force: bool, write: bool = True):
    """Decide what a run into `folder` keeps, and (with `write`) set the journal up for it: a Prepared. Raises
    JournalError instead of destroying finished trials. Without `write` nothing is changed (a dry run)."""
    path = folder / NAME
    if not resume:
        if not force and (refusal := _refusal(folder, configs, trials)) is not None:
            raise refusal
        if not path.is_file():
            return Prepared([], [])
        if not force:  # an empty journal (a run stopped before its first trial): nothing to keep, no backup to replace
            if write:
                path.unlink()
            return Prepared([], [])
        n = finished(folder)
        if write:
            os.replace(path, folder / BACKUP)
        verb = "is now" if write else "would become"
        return Prepared([], [f"--force: the old journal ({n} trials) {verb} {folder / BACKUP}"])
    if not path.is_file() and finished(folder):
        raise JournalError(
            f"{folder}: holds trials.csv but no journal ({NAME}) to resume from; --force without --resume to start over"
        )
    s = scan(path, configs, trials)
    if s.problems and not force:
        raise error(s, trials)
    notes = []
    if s.problems:
        verb = "dropped" if write else "would drop"
        notes.append(f"--force: {verb} {len(s.problems)} bad lines of {path}; the old journal is kept as {BACKUP}")
        if write:
            os.replace(path, folder / BACKUP)
    elif s.torn is not None:
        notes.append(f"{path}: line {s.torn}: an unfinished last line (an interrupted write) dropped; it runs again")
    if write and (s.problems or s.torn is not None):
        rewrite(path, s.records)
    return Prepared(list(s.records), notes)


def rewrite(path: Path, records) -> None:
    atomic_write_text(path, "".join(dumps(r) + "\n" for r in records))


def dumps(record: dict) -> str:
    """A record's journal line: its JSON with `check`, a digest of the rest, last (so an edit by hand shows)."""
    text = json.dumps({k: v for k, v in record.items() if k != "check"}, default=_json_default)
    return f'{text[:-1]}, "check": "{_digest(text)}"}}'


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def edited(obj: dict) -> bool:
    """Whether a parsed record's content differs from what its `check` was made of (a record without one, from an
    older dgrasp, is taken as it is)."""
    if "check" not in obj:
        return False
    body = {k: v for k, v in obj.items() if k != "check"}
    return obj["check"] != _digest(json.dumps(body))


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


class Journal:
    """The append-only writer: each record is one write(2) of a whole line, fsynced before append() returns.

    A trial already in the journal (this run's, or one appended since the last look by whoever held the folder)
    is refused at append time, so the journal never holds a trial twice; appends are made under the folder lock.
    A write that fails (a full disk) is cut back to the last whole line before the error propagates, so the
    journal never ends in a torn line it wrote."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._fd: int | None = None
        self._scanned = 0  # bytes of the file read for keys so far
        self._keys: set[tuple[str, int]] = set()

    def open(self) -> Journal:
        self._fd = os.open(self.path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o666)
        self._scanned, self._keys = 0, set()
        return self

    def append(self, record: dict) -> bool:
        """Append `record` unless its trial is in the journal already; False when refused as a duplicate."""
        self._catch_up()
        key = (record["config"], record["trial"])
        if key in self._keys:
            return False
        data = (dumps(record) + "\n").encode("utf-8")
        size = os.fstat(self._fd).st_size
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(self._fd, view) :]
            os.fsync(self._fd)
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, size)  # no torn line: the record is written whole or not at all
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None
        self._keys.add(key)
        return True

    def _catch_up(self) -> None:
        """Read the keys of every whole line written since the last look (by this process or another), from the
        file this writer appends to (wherever its folder is now)."""
        size = os.fstat(self._fd).st_size
        if size <= self._scanned:
            return
        data = b""
        while len(data) < size - self._scanned:
            chunk = os.pread(self._fd, size - self._scanned - len(data), self._scanned + len(data))
            if not chunk:
                break
            data += chunk
        end = data.rfind(b"\n") + 1
        for raw in data[:end].split(b"\n"):
            with contextlib.suppress(ValueError, TypeError, KeyError, RecursionError):
                obj = json.loads(raw)
                self._keys.add((obj["config"], obj["trial"]))
        self._scanned += end

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> Journal:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()
