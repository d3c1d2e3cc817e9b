"""Studies recognised by their grid: a run whose grid varies `planner.ik_call_s` is a compute-cost study, one that
varies `predictor.lam` or `predictor.memory_s` a forgetting study."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from dgrasp.report.catalog.labels import GEOMETRY_PAPER, grid_keys, labelled, setting_labels
from dgrasp.report.catalog.sources import Source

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


FORGETTING_KEYS = ("predictor.lam", "predictor.memory_s")  # a run whose grid varies one of these: forgetting study


def is_forgetting(source: Source) -> bool:
    """True when the source's summary has `predictor.lam` or `predictor.memory_s` among its grid columns."""
    return source.summary is not None and any(k in grid_keys(source.summary) for k in FORGETTING_KEYS)


def profile_text(path: dict | None) -> str:
    """A spec's path speed and profile in words: 'step 0.1 → 0.3 m/s at 0.3–1.5 s', 'segments 0.1 m/s, 1 → 0.6×'."""
    path = path or {}
    profile, speed = path.get("profile") or {"type": "constant"}, path.get("speed", float("nan"))
    kind = profile.get("type", "constant")
    at = profile.get("at")
    when = f"{at[0]:g}–{at[1]:g} s" if isinstance(at, list | tuple) else f"{at:g} s" if at is not None else ""
    texts = {
        "step": lambda: f"step {speed:g} → {profile.get('to', float('nan')):g} m/s at {when}",
        "ramp": lambda: f"ramp {speed:g} → {profile.get('to', float('nan')):g} m/s from {when}",
        "segments": lambda: f"segments {speed:g} m/s, 1 → {profile.get('end_factor', 0.6):g}×",
        "random": lambda: f"random {profile.get('low'):g}–{profile.get('high'):g} m/s, {profile.get('rate'):g}/s",
        "stop_and_go": lambda: f"stop and go {speed:g} m/s",
        "modulated": lambda: f"modulated {speed:g} m/s ± {profile.get('amplitude'):g}",
    }
    return texts.get(kind, lambda: f"constant {speed:g} m/s")()


def forgetting_table(sources: Sequence[Source]) -> pd.DataFrame | None:
    """The summary rows of every forgetting study with `profile` (in words), `controller`, `detector`, `memory`
    (lam | memory_s: which key the grid varied) and `lam` (the forgetting factor in effect: memory_s converted at
    the run's observer rate, λ = exp(−1/(rate·memory_s))); None when there is none."""
    frames = []
    for source in filter(is_forgetting, sources):
        spec = source.spec or {}
        frame = source.summary.copy()
        rate = float((spec.get("observer") or {}).get("rate_hz", 30.0))
        predictor, controller = spec.get("predictor") or {}, spec.get("controller") or {}
        kind = "memory_s" if "predictor.memory_s" in frame.columns else "lam"
        if kind == "memory_s":
            lam = np.exp(-1.0 / (rate * frame["predictor.memory_s"].astype(float)))
        else:
            lam = frame["predictor.lam"].astype(float).fillna(1.0)
        frames.append(
            frame.assign(
                source=source.display,
                profile=profile_text(spec.get("path")),
                controller=_column(frame, "controller.type", controller.get("type", "intercept")),
                detector=_column(frame, "predictor.detector", predictor.get("detector", "off")),
                memory=kind,
                lam=lam,
            )
        )
    return pd.concat(frames, ignore_index=True) if frames else None


def _column(frame: pd.DataFrame, key: str, default) -> pd.Series:
    return frame[key].astype(str) if key in frame.columns else pd.Series([str(default)] * len(frame), index=frame.index)
