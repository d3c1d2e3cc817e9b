"""The tables of a running batch (trials.csv, summary.csv, examples.csv), kept current from its records at a cost
that does not grow with their size, and never written once the run's folder has left its path."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from dgrasp.files import atomic_write_csv
from dgrasp.runs.tables import examples_frame, summary_frame, trials_frame
from dgrasp.spec.grid import GridPoint

REFRESH_S = 2.0  # rewrite the CSVs at most this often while running (s)
REFRESH_SHARE = 0.05  # and at most this share of the run's time: the next rewrite waits 1/share × the last one


class FolderMoved(Exception):
    """The run's folder was moved or removed while it ran: nothing more is written at its old path."""

    def __init__(self, old: Path, where: Path | None):
        self.where = where
        now = f"moved to {where}" if where is not None else "removed"
        super().__init__(f"{old}: the run folder was {now} while the run wrote to it")


@dataclass
class LiveTables:
    """The records of a run and the CSVs written from them while it runs: at most every REFRESH_S, and never more
    than REFRESH_SHARE of the time (a rewrite that took d seconds waits d / REFRESH_SHARE for the next), so the
    cost of keeping the tables current does not grow with their size."""

    points: Sequence[GridPoint]
    out_dir: Path
    records: list[dict]
    new: list[dict] = field(default_factory=list)
    lock: object = None  # the run's RunLock: no rewrite once its folder is not at out_dir
    _next: float = 0.0  # perf_counter time before which no rewrite starts

    def add(self, record: dict) -> None:
        self.records.append(record)
        self.new.append(record)
        self.refresh()

    def refresh(self, force: bool = False) -> tuple[pd.DataFrame, pd.DataFrame] | None:
        start = time.perf_counter()
        if not force and start < self._next:
            return None
        if self.lock is not None and not self.lock.held():
            raise FolderMoved(self.out_dir, self.lock.moved_to())
        frame = trials_frame(self.records, self.points)
        summary = summary_frame(frame, self.points)
        atomic_write_csv(self.out_dir / "trials.csv", frame)
        atomic_write_csv(self.out_dir / "summary.csv", summary)
        atomic_write_csv(self.out_dir / "examples.csv", examples_frame(self.records, self.points))
        end = time.perf_counter()
        self._next = end + max(REFRESH_S, (end - start) / REFRESH_SHARE)
        return frame, summary
