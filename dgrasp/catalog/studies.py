"""Studies recognised by their grid: a run whose grid varies `planner.ik_call_s` is a compute-cost study."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from dgrasp.catalog.labels import GEOMETRY_PAPER, grid_keys, labelled, setting_labels
from dgrasp.catalog.sources import Source

COMPUTE_KEY = "planner.ik_call_s"  # sim time charged per IK solve (s)


def is_compute_cost(source: Source) -> bool:
    """True when the source's summary has `planner.ik_call_s` among its grid columns."""
    return source.summary is not None and COMPUTE_KEY in grid_keys(source.summary)


def compute_cost_table(sources: Sequence[Source]) -> pd.DataFrame | None:
    """The summary rows of every compute-cost study, with `ik_call_s` (s per IK solve) and `series` (one line per
    run, speed and other grid keys, naming the geometry), sorted by series then cost; None when there is none."""
    frames = []
    for source in filter(is_compute_cost, sources):
        frame = labelled(source, "summary")
        series = setting_labels(source.summary, True, source, exclude=(COMPUTE_KEY,))
        where = frame["layout"].map(lambda g: "the paper's geometry" if g == GEOMETRY_PAPER else "dgrasp's geometry")
        frames.append(frame.assign(ik_call_s=frame[COMPUTE_KEY].astype(float), series=series + " — " + where))
    if not frames:
        return None
    table = pd.concat(frames, ignore_index=True)
    order = {s: i for i, s in enumerate(dict.fromkeys(table["series"]))}
    return table.sort_values(["series", "ik_call_s"], key=lambda c: c.map(order) if c.name == "series" else c)
