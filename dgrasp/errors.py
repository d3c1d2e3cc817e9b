"""Input the user must fix (exit 2) that is not a spec key, and one-line notes on stderr.

A SpecError (dgrasp.spec) names a spec file and a key; an InputError names an option, a folder or a file. Both
print as one line and leave nothing written.
"""

from __future__ import annotations

import errno
import sys


class InputError(ValueError):
    """Bad input outside the spec: an option, an output folder, a journal, a lock. Its message is one line."""


# errno values that mean the storage failed (full, over quota, too large, read-only, failing), not dgrasp
STORAGE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO})


def is_storage_error(exc: BaseException) -> bool:
    """Whether `exc` is an OSError of the disk itself (STORAGE_ERRNOS)."""
    return isinstance(exc, OSError) and exc.errno in STORAGE_ERRNOS


class StorageError(Exception):
    """A run stopped because its disk failed (full, over quota, read-only): one line saying what was kept and how
    to go on (exit 1)."""


def note(message: str) -> None:
    """Tell the user something on stderr, one line, without stopping: `dgrasp: <message>`."""
    print(f"dgrasp: {message}", file=sys.stderr, flush=True)


def one_line(exc: BaseException) -> str:
    """`Type: first line of the message` (the reason run.json records for a failure)."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
