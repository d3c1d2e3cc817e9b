"""Run folders: the resolved spec, provenance (run.json), and one run per folder at a time."""

from __future__ import annotations

import contextlib
import json
import os
import platform
import socket
import subprocess
import sys
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

from dgrasp.errors import is_storage_error, note, one_line
from dgrasp.files import atomic_write_json, atomic_write_text, json_bytes, overwrite_in_place
from dgrasp.runs.lock import RunLock, stale_note
from dgrasp.spec import ExperimentSpec, spec_to_yaml

PROJECT_ROOT = Path(__file__).resolve().parents[2]  # the checkout: dgrasp/runs/folders.py → .


def default_out_dir(spec: ExperimentSpec, command: str) -> Path:
    """results/<spec name>/<command>/ relative to the working directory."""
    return Path("results") / spec.name / command


def git_state(root: Path = PROJECT_ROOT) -> dict:
    """The commit and dirty flag of the checkout dgrasp runs from, or None values outside git. Dirty means a
    tracked file outside results/ differs from the commit: the results a run is writing are its output, not its
    source, so `make reproduce` over committed results stays clean."""

    def run(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=5, check=True)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip()

    commit = run("rev-parse", "HEAD")
    status = run("status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)results") if commit else None
    return {"commit": commit, "dirty": bool(status) if status is not None else None}


def versions() -> dict:
    def version(name: str) -> str | None:
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return None

    return {
        "dgrasp": version("dgrasp"),
        "python": platform.python_version(),
        **{name: version(name) for name in ("pybullet", "numpy", "pandas", "matplotlib")},
    }


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


@dataclass
class RunFolder:
    """One run's output folder. Create it only after every input has been validated."""

    path: Path
    command: str
    spec: ExperimentSpec | None = None
    argv: Sequence[str] = field(default_factory=lambda: list(sys.argv))
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)

    def start(self) -> RunFolder:
        self.path.mkdir(parents=True, exist_ok=True)
        if self.spec is not None:
            atomic_write_text(self.path / "spec.yaml", spec_to_yaml(self.spec))
        self.info = {
            "command": self.command,
            "argv": list(self.argv),
            "seed": self.spec.seed if self.spec is not None else None,
            "versions": versions(),
            "git": git_state(),
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "start": _now(),
            "end": None,
            "status": "running",
        }
        self.write_info()
        return self

    def write_info(self) -> None:
        write_run_json(self.path / "run.json", self.info)

    def finish(self, status: str = "ok", **extra: object) -> None:
        self.info.update(extra, end=_now(), status=status)
        self.write_info()


def write_run_json(path: Path, info: dict) -> None:
    """Write run.json atomically; on a full disk, in place (where it fits in the blocks the file holds), so a run
    can still say how it ended. Raises the OSError of the atomic write when neither works."""
    try:
        atomic_write_json(path, info)
    except OSError as exc:
        if not is_storage_error(exc) or not path.is_file():
            raise
        try:
            overwrite_in_place(path, json_bytes(info))
        except OSError:
            raise exc from None


@contextlib.contextmanager
def locked_run(path: str | Path, argv: Sequence[str] = ()) -> Iterator[RunLock]:
    """Hold run folder `path` for one run (RunLock: a second run is refused, a stale lock reported and taken over),
    and never leave this run's run.json at `running`: `interrupted` after KeyboardInterrupt (SIGINT, SIGTERM),
    `failed` with the reason and the traceback after any other exception."""
    with RunLock(path, " ".join(argv)) as lock:
        stale = stale_note(lock)
        if stale:
            note(stale)
        try:
            yield lock
        except KeyboardInterrupt:
            settle(Path(path), "interrupted")
            raise
        except Exception as exc:
            if settle(Path(path), "failed", exc):
                exc.run_folder = str(path)  # where the CLI says the traceback is
            raise


def settle(path: Path, status: str, exc: BaseException | None = None) -> bool:
    """Set the status of run.json in `path` if this process wrote it and it still says `running`; True if set."""
    info_path = path / "run.json"
    try:
        info = json.loads(info_path.read_text())
    except (OSError, ValueError):
        return False
    if info.get("status") != "running" or info.get("pid") != os.getpid():
        return False
    info.update(status=status, end=_now())
    if exc is not None and is_storage_error(exc):  # the disk, not dgrasp: no traceback (and room for the rest)
        info.update(error=f"storage: {exc.filename or path}: {exc.strerror}")
    elif exc is not None:
        info.update(error=one_line(exc), traceback="".join(traceback.format_exception(exc)))
    try:
        write_run_json(info_path, info)
    except OSError:
        return False
    return True
