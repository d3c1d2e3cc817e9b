"""Jobs the bench runs in worker processes (module-level, so a process pool can pickle them)."""

from __future__ import annotations

import os


def rss_bytes() -> int:
    """This process's resident set size now (bytes), from /proc/self/statm."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def trial_rss(spec_json: str, trial: int) -> tuple[int, int, bool]:
    """Run one trial; return (worker pid, RSS after it in bytes, success)."""
    from dgrasp.spec import ExperimentSpec
    from dgrasp.trial.run import run_trial

    result = run_trial(ExperimentSpec.model_validate_json(spec_json), trial)
    return os.getpid(), rss_bytes(), result.success


def stand_in_trial(spec_json: str, trial: int, example: bool | None = None) -> dict:
    """A trial job that runs no simulation: a recorded trial row of `spec_json` at once, so a batch's own
    bookkeeping (journal, tables, summary) is all that is timed."""
    from dgrasp.failures import Failure
    from dgrasp.spec import ExperimentSpec
    from dgrasp.trial.recorder import failed_result

    spec = ExperimentSpec.model_validate_json(spec_json)
    return {"row": failed_result(spec, trial, Failure.NOT_CONVERGED, "stand-in").row(), "example": None}
