"""Everything that touches PyBullet lives here. PyBullet's own console output goes to a log file, not stdout.

The log is $DGRASP_PYBULLET_LOG when set (the CLI points it into the run folder), else the null device.

May import: planning, motion, spec, and dgrasp's shared modules. The only package that imports pybullet.
"""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def console_to_log():
    """Send C-level stdout/stderr (PyBullet prints there directly) to the PyBullet log for the duration."""
    target = os.environ.get("DGRASP_PYBULLET_LOG") or os.devnull
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    try:
        fd = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    except OSError:
        fd = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for f in (fd, *saved):
            os.close(f)


with console_to_log():
    import pybullet  # noqa: F401  (prints its build time on import)
