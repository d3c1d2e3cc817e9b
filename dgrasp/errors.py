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


FRAME_SIDE_PX = (16, 4096)  # a rendered frame's width and height (px): TinyRenderer divides by zero at 0 and
# aborts on a negative side; the largest frame, 4096 × 4096, took 36 s and 1.3 GB peak to render on 2 cores


def checked_frame_size(size, name: str) -> tuple[int, int]:
    """(width, height) of a rendered frame, each an integer within FRAME_SIDE_PX (px); InputError naming `name`
    otherwise (the CLI's --size, the Gym environment's render_size)."""
    lo, hi = FRAME_SIDE_PX
    sides = tuple(size) if isinstance(size, tuple | list) else ()
    if len(sides) != 2 or not all(_is_int(v) and lo <= int(v) <= hi for v in sides):
        got = repr(size) if len(repr(size)) <= 60 else repr(size)[:59] + "…"
        raise InputError(f"{name}: expected (width, height) in pixels, each an integer from {lo} to {hi}, got {got}")
    return int(sides[0]), int(sides[1])


def _is_int(value) -> bool:
    """An integer (Python's or numpy's), not a bool and not a float with an integral value."""
    import numbers

    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


class StorageError(Exception):
    """A run stopped because what it stands on failed (its disk: full, over quota, read-only; or its Dask
    scheduler): one line saying what was kept and how to go on (exit 1)."""


def note(message: str) -> None:
    """Tell the user something on stderr, one line, without stopping: `dgrasp: <message>`."""
    print(f"dgrasp: {message}", file=sys.stderr, flush=True)


def _lines(exc: BaseException) -> list[str]:
    return [line.strip() for line in str(exc).splitlines() if line.strip()]


def first_line(exc: BaseException) -> str:
    """The exception's first non-empty line, stripped (a library's message may go on with a dump of its input),
    or its type's name when it has none."""
    lines = _lines(exc)
    return lines[0] if lines else type(exc).__name__


def one_line(exc: BaseException) -> str:
    """`Type: first line of the message` (the reason run.json records for a failure)."""
    lines = _lines(exc)
    return f"{type(exc).__name__}: {lines[0]}" if lines else type(exc).__name__
