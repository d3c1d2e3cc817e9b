"""One run per folder: an exclusive flock(2) on the run folder itself, held through an open descriptor for the whole
run, and DIR/run.lock, a small JSON file naming the holder (pid, host, command, start time), flocked as well (a
network filesystem such as NFS may lock a folder for one host only, but locks a file for every host).

The kernel drops the lock when the holder dies, however it dies, and no file operation can fake it: removing or
replacing run.lock under a live run lets no second run in, because the lock is on the folder, not on the file.
run.lock only says who holds it; it is removed on a clean release. A run.lock left in a folder nobody holds was
left by a run that was killed: it is reported as stale and taken over. On a filesystem without flock the holder's
pid in run.lock is checked instead (same host only).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import socket
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path

from dgrasp.errors import InputError

LOCK_NAME = "run.lock"
_NO_LOCKS = (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS)


class LockError(InputError):
    """The run folder is held by another run (or cannot be locked)."""


@dataclass(frozen=True)
class Holder:
    """Who holds (or held) a run folder's lock."""

    pid: int
    host: str
    command: str
    since: str  # ISO 8601, UTC

    @classmethod
    def me(cls, command: str) -> Holder:
        now = datetime.now(timezone.utc).isoformat(timespec="seconds")
        return cls(os.getpid(), socket.gethostname(), command, now)

    @classmethod
    def parse(cls, text: str) -> Holder | None:
        try:
            data = json.loads(text)
            return cls(int(data["pid"]), str(data["host"]), str(data.get("command", "")), str(data.get("since", "")))
        except (ValueError, TypeError, KeyError):
            return None

    def alive(self) -> bool | None:
        """Whether the holder's process still runs; None when it is on another host."""
        if self.host != socket.gethostname():
            return None
        try:
            os.kill(self.pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True

    def describe(self) -> str:
        what = f" ({self.command})" if self.command else ""
        return f"pid {self.pid} on {self.host}{what}, since {self.since or '?'}"


class RunLock:
    """Hold `folder` for one run: `with RunLock(folder, "dgrasp evaluate ..."):`. Creates the folder (and removes
    it again on release if it is still empty and this lock created it). Raises LockError when another run holds it.
    """

    def __init__(self, folder: str | Path, command: str = ""):
        self.folder, self.command = Path(folder), command
        self.path = self.folder / LOCK_NAME
        self.stale: Holder | None = None  # the holder of a stale lock taken over
        self._fd: int | None = None  # the folder, open and flocked while the run holds it
        self._file_fd: int | None = None  # run.lock, flocked too: a network filesystem may lock folders per host
        self._created: list[Path] = []

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()

    def acquire(self) -> RunLock:
        try:
            self._created = _make_dirs(self.folder)
            fd = self._lock()
        except OSError as exc:
            self._remove_created()
            raise _cannot(self.folder, exc) from None
        except BaseException:
            self._remove_created()
            raise
        try:
            previous = _read(self.path)
            _write_holder(self.path, Holder.me(self.command))
        except BaseException as exc:
            os.close(fd)
            self._close_file()
            self._remove_created()
            if isinstance(exc, OSError):
                raise _cannot(self.folder, exc) from None
            raise
        self._fd = fd
        self.stale = Holder.parse(previous) if previous.strip() else None
        return self

    def _lock(self) -> int:
        """Open the folder and flock it, or (no flock on this filesystem) check run.lock's holder."""
        fd = os.open(self.folder, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            self._file_fd = _flock_file(self.path)
        except BlockingIOError:
            os.close(fd)
            raise _held(self.folder) from None
        except OSError as exc:
            if exc.errno not in _NO_LOCKS:
                os.close(fd)
                raise
            holder = Holder.parse(_read(self.path))
            if holder is not None and holder.pid != os.getpid() and holder.alive() is not False:
                os.close(fd)
                raise _held(self.folder) from None
        return fd

    def held(self) -> bool:
        """Whether this lock still holds the folder at its path (False once released, or if the folder was
        removed or replaced under the run)."""
        return self._fd is not None and _same_file(self._fd, self.folder)

    def moved_to(self) -> Path | None:
        """Where the held folder is now if it was moved (renamed) under the run, else None (in place, removed, or a
        system that cannot say)."""
        if self._fd is None or self.held():
            return None
        try:
            now = os.readlink(f"/proc/self/fd/{self._fd}")
        except OSError:
            return None
        return None if now.endswith(" (deleted)") else Path(now)

    def release(self) -> None:
        if self._fd is None:
            return
        try:  # through the folder's own descriptor: the right run.lock wherever the folder is now
            holder = Holder.parse(_read(LOCK_NAME, self._fd))
            if holder is not None and holder.pid == os.getpid():
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(LOCK_NAME, dir_fd=self._fd)
        finally:
            os.close(self._fd)
            self._fd = None
            self._close_file()
            self._remove_created()

    def _close_file(self) -> None:
        if self._file_fd is not None:
            os.close(self._file_fd)
            self._file_fd = None

    def _remove_created(self) -> None:
        for path in reversed(self._created):
            try:
                path.rmdir()
            except FileNotFoundError:
                continue
            except OSError:
                break
        self._created = []


def _cannot(folder: Path, exc: OSError) -> LockError:
    return LockError(f"{folder}: cannot create or lock the run folder ({exc.strerror or exc})")


def _held(folder: Path) -> LockError:
    holder = Holder.parse(_read(Path(folder) / LOCK_NAME))
    who = holder.describe() if holder else "an unknown process"
    return LockError(f"{folder}: in use by another dgrasp run ({who}); wait for it or use another --out")


def check_free(folder: str | Path) -> None:
    """Raise LockError if another run holds `folder` now (a probe that writes nothing)."""
    try:
        fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        raise _held(Path(folder)) from None
    except OSError:
        return
    finally:
        os.close(fd)


def _make_dirs(folder: Path) -> list[Path]:
    """mkdir -p; returns the folders it will create, outermost first (recorded before, so a failure can undo)."""
    missing = []
    for path in (folder, *folder.parents):
        if path.exists():
            break
        missing.append(path)
    created = list(reversed(missing))
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        for path in reversed(created):
            with contextlib.suppress(OSError):
                path.rmdir()
        raise
    return created


def _read(path: Path | str, dir_fd: int | None = None) -> str:
    """run.lock's text ('' when absent or unreadable; at most 4 KiB), its path relative to `dir_fd` if given."""
    try:
        fd = os.open(path, os.O_RDONLY, dir_fd=dir_fd)
    except OSError:
        return ""
    try:
        return os.read(fd, 4096).decode("utf-8", "replace")
    except OSError:
        return ""
    finally:
        os.close(fd)


def _write_holder(path: Path, holder: Holder) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
    try:
        os.write(fd, (json.dumps(asdict(holder)) + "\n").encode())
    finally:
        os.close(fd)


def _flock_file(path: Path) -> int | None:
    """run.lock opened (created, never truncated) and flocked: the descriptor, or None where the filesystem has no
    flock. Raises BlockingIOError when another process holds it (on NFS: a run on another host)."""
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in _NO_LOCKS:
            return None
        raise
    return fd


def _same_file(fd: int, path: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def stale_note(lock: RunLock) -> str | None:
    """The one-line report of a stale lock that was taken over, or None."""
    h = lock.stale
    if h is None:
        return None
    state = {False: "no longer running", None: "on another host"}.get(h.alive(), "no longer holding it")
    return f"{lock.path}: stale lock of {h.describe()} ({state}) taken over"
