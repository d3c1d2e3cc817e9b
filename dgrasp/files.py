"""Files written so that a reader sees the old version or the new one, never a part (atomic replace), with the
usual permissions (readable by group and others as the umask allows)."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
from pathlib import Path

import pandas as pd

from dgrasp.errors import InputError


def file_mode() -> int:
    """The mode a new file gets from open(): 0o666 less the umask (group/other-readable under the usual 022)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write `data` to `path` so that readers see the old file or the new one, never a part. The file gets the
    usual mode (file_mode), not mkstemp's 0600, so a shared cache stays readable by the group."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, file_mode())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        if exc.filename is None and exc.errno is not None:  # a failed write(2) names no file: name this one
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def overwrite_in_place(path: str | Path, data: bytes) -> None:
    """Rewrite a small existing file in place, for when its atomic rewrite failed for want of space: only when
    `data` fits in the blocks the file already holds, so the write needs no new block. Raises OSError otherwise;
    a write that fails part-way (a copy-on-write disk, an I/O error) puts the old bytes back where it can."""
    fd = os.open(path, os.O_RDWR)
    try:
        if len(data) > os.fstat(fd).st_blocks * 512:
            raise OSError(errno.ENOSPC, "no space to rewrite it in place", str(path))
        old = os.pread(fd, os.fstat(fd).st_size, 0)
        try:
            _write_at_start(fd, data)
        except OSError:
            with contextlib.suppress(OSError):
                _write_at_start(fd, old)
            raise
    finally:
        os.close(fd)


def _write_at_start(fd: int, data: bytes) -> None:
    offset = 0
    while offset < len(data):
        offset += os.pwrite(fd, data[offset:], offset)
    os.ftruncate(fd, len(data))
    os.fsync(fd)


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def json_bytes(data: object) -> bytes:
    """The JSON files' text: indented, keys in insertion order, anything else as str()."""
    return (json.dumps(data, indent=2, sort_keys=False, default=str) + "\n").encode("utf-8")


def atomic_write_json(path: str | Path, data: object) -> None:
    atomic_write_bytes(path, json_bytes(data))


def atomic_write_csv(path: str | Path, frame: pd.DataFrame) -> None:
    """Write a DataFrame as CSV (no index, '\\n' line endings, floats at full precision)."""
    atomic_write_text(path, frame.to_csv(index=False, lineterminator="\n"))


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
