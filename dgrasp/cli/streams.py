"""Standard streams that cannot fail a run: a closed stdin, stdout or stderr (`>&-`), a reader that went away
(`| head`) or a full device behind stdout only lose what would have been printed, never a trial or a result.

guard_streams() first puts /dev/null on each closed descriptor 0–2, so no file a run opens (its journal) can take
descriptor 1 or 2 and receive what is printed; then it wraps stdout and stderr so that a failed write is dropped
(said once on stderr, when stderr still works) and later writes go to /dev/null.
"""

from __future__ import annotations

import errno
import io
import os
import sys

from dgrasp.errors import STORAGE_ERRNOS

LOST = STORAGE_ERRNOS | {errno.EPIPE, errno.EBADF}  # a write that fails for these is lost, not a bug


def guard_streams() -> None:
    """Make descriptors 0–2 valid and sys.stdout / sys.stderr writes that never raise (idempotent)."""
    for fd, mode in ((0, os.O_RDONLY), (1, os.O_WRONLY), (2, os.O_WRONLY)):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, mode)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
    for name, fd in (("stdout", 1), ("stderr", 2)):
        stream = getattr(sys, name)
        if isinstance(stream, ForgivingStream):
            continue
        if stream is None:
            stream = io.TextIOWrapper(io.FileIO(fd, "w", closefd=False), line_buffering=True)
        setattr(sys, name, ForgivingStream(stream, name, fd))


class ForgivingStream(io.TextIOBase):
    """A text stream whose writes cannot fail: after the first lost write (LOST errnos), descriptor `fd` is
    pointed at /dev/null and everything later is dropped."""

    def __init__(self, stream, name: str, fd: int):
        self._stream, self._name, self._fd, self._lost = stream, name, fd, False

    def write(self, text: str) -> int:
        if not self._lost:
            try:
                self._stream.write(text)
            except OSError as exc:
                self._lose(exc)
        return len(text)

    def flush(self) -> None:
        if not self._lost:
            try:
                self._stream.flush()
            except OSError as exc:
                self._lose(exc)

    def _lose(self, exc: OSError) -> None:
        if exc.errno not in LOST:
            raise exc
        self._lost = True
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, self._fd)  # what the stream still buffers, and any later write to the descriptor, is dropped
        os.close(null)
        if self._name == "stdout":
            try:
                print(
                    f"dgrasp: stdout failed ({exc.strerror}); what dgrasp prints is lost, the files it writes are not",
                    file=sys.stderr,
                    flush=True,
                )
            except OSError:
                pass

    def isatty(self) -> bool:
        return not self._lost and self._stream.isatty()

    def fileno(self) -> int:
        return self._fd

    def writable(self) -> bool:
        return True

    @property
    def encoding(self) -> str:
        return getattr(self._stream, "encoding", "utf-8")

    @property
    def errors(self) -> str | None:
        return getattr(self._stream, "errors", None)

    @property
    def buffer(self):
        return self._stream.buffer
