"""The per-object table of the results README: every run on an object other than the cube, one row per object,
path, speed and controller, from the run folders alone."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from dgrasp.report.catalog.sources import Source
from dgrasp.stats import wilson_interval

NAMED_KEYS = {"cuboid": "dims", "cylinder": "radius", "mesh": "urdf", "random_urdf": "index"}


def object_name(obj: dict, row: pd.Series | None = None) -> str:
    """An object in words from its spec section (a grid over object keys overrides it by the summary row)."""
    obj = dict(obj)
    if row is not None:
        obj |= {k.split(".", 1)[1]: row[k] for k in row.index if str(k).startswith("object.")}
    shape = obj.get("shape", "cube")
    if shape == "cuboid":
        return "cuboid " + " × ".join(f"{float(d) * 100:g}" for d in obj["dims"]) + " cm"
    if shape == "cylinder":
        return f"cylinder r {float(obj['radius']) * 100:g} cm h {float(obj['height']) * 100:g} cm"
    if shape == "mesh":
        return f"{obj['urdf']} × {float(obj.get('scale', 1)):g}"
    if shape == "random_urdf":
        return f"random_urdf {int(obj['index']):03d} × {float(obj.get('scale', 1)):g}"
    return f"cube {float(obj.get('size', 0.05)) * 100:g} cm"


def _yaw_error(source: Source, row: pd.Series, keys: Sequence[str]) -> float:
    trials = source.trials
    if trials is None or "yaw_error" not in trials:
        return float("nan")
    mask = pd.Series(True, index=trials.index)
    for k in keys:
        if k in trials:
            mask &= trials[k].astype(str) == str(row[k])
    return float(pd.to_numeric(trials.loc[mask, "yaw_error"], errors="coerce").mean())


def objects_rows(sources: Sequence[Source]) -> list[tuple]:
    rows = []
    for source in sources:
        spec = source.spec or {}
        obj = spec.get("object") or {}
        if source.summary is None or obj.get("shape", "cube") == "cube":
            continue
        keys = [k for k in source.summary.columns if "." in str(k)]
        controller = (spec.get("controller") or {}).get("type", "intercept")
        for _, row in source.summary.iterrows():
            n, k = int(row["trials"]), int(row["successes"])
            lo, hi = wilson_interval(k, n)
            refused = "ungraspable" in str(row.get("failures", ""))
            rows.append(
                (
                    object_name(obj, row),
                    row["path"],
                    f"{float(row['speed']):g}",
                    row.get("controller.type", controller),
                    "ungraspable" if refused and k == 0 else f"{k}/{n}",
                    f"[{lo:.2f}, {hi:.2f}]",
                    f"{_yaw_error(source, row, keys):.1f}",
                    source.label,
                )
            )
    return rows


def objects_section(sources: Sequence[Source], picture: str | None = None) -> str | None:
    """## Objects: one row per object setting (successes, Wilson 95 % interval, mean yaw error at the close), and
    `picture` (a relative link to figures/objects.png) when given."""
    rows = objects_rows(sources)
    if not rows:
        return None
    head = "| object | path | speed (m/s) | controller | successes | 95 % interval | yaw error (°) | run |"
    lines = [head, "|---|---|---|---|---|---|---|---|"] + ["| " + " | ".join(map(str, r)) + " |" for r in rows]
    intro = (
        "Objects other than the cube (the cube's settings are above): the grasp is synthesised from each object's "
        "collision shape (docs/objects.md); `ungraspable` objects are refused before their trials. The yaw error "
        "is the gripper's yaw off the one the grasp needs at the close, modulo a half turn."
    )
    parts = ["## Objects", intro, "\n".join(lines)]
    if picture:
        parts.append(
            f"Each object from above with its grasp (fingers where the open gripper waits):\n\n![objects]({picture})"
        )
    return "\n\n".join(parts)
