"""The per-object table of the results README: every run on an object other than the cube, one row per object,
path, speed and controller, from the run folders alone."""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from dgrasp.report.catalog.sources import Source
from dgrasp.stats import wilson_interval

NAMED_KEYS = {"cuboid": "dims", "cylinder": "radius", "mesh": "urdf", "random_urdf": "index"}
HELD_OUT = "held-out"  # a run folder whose label has this holds objects no test or study tunes on
BINS = ((1.0, "100 %"), (0.9, "90–99 %"), (0.8, "80–89 %"), (0.5, "50–79 %"), (0.0, "< 50 %"))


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
    sets = random_sets_table(sources)
    if sets:
        parts.append(sets)
    if picture:
        parts.append(
            f"Each object from above with its grasp (fingers where the open gripper waits):\n\n![objects]({picture})"
        )
    return "\n\n".join(parts)


def random_sets_rows(sources: Sequence[Source]) -> list[tuple]:
    """Per run over random_urdf objects and controller: the set (tuned, or held-out: objects no test or study
    tunes on), objects attempted and refused as ungraspable, the mean and worst success rate of those attempted,
    and how many objects fall in each of BINS."""
    rows = []
    for source in sources:
        obj = (source.spec or {}).get("object") or {}
        summary = source.summary
        if summary is None or obj.get("shape") != "random_urdf" or "object.index" not in summary:
            continue
        kind = HELD_OUT if HELD_OUT in source.label else "tuned"
        controller = ((source.spec or {}).get("controller") or {}).get("type", "intercept")
        frame = summary.assign(controller=summary.get("controller.type", controller))
        for name, group in frame.groupby("controller", sort=False):
            rate = group["successes"] / group["trials"]
            refused = (group["successes"] == 0) & group["failures"].astype(str).str.contains("ungraspable")
            tried = rate[~refused]
            worst = group.loc[tried.idxmin(), "object.index"] if len(tried) else None
            counts = [0] * len(BINS)
            for r in tried:
                counts[next(i for i, (low, _) in enumerate(BINS) if r >= low - 1e-12)] += 1
            rows.append(
                (
                    source.label,
                    kind,
                    name,
                    f"{len(tried)} / {len(group)}",
                    str(int(refused.sum())),
                    f"{tried.mean():.1%}" if len(tried) else "–",
                    f"{int(worst):03d}: {tried.min():.0%}" if worst is not None else "–",
                    ", ".join(f"{label} {n}" for (_, label), n in zip(BINS, counts, strict=True) if n),
                )
            )
    return rows


def random_sets_table(sources: Sequence[Source]) -> str | None:
    """The random_urdf sets as a table (random_sets_rows), or None when no run is over random_urdf objects."""
    rows = random_sets_rows(sources)
    if not rows:
        return None
    head = "| run | set | controller | objects attempted | refused | mean success | worst object | objects by success |"
    lines = [head, "|---|---|---|---|---|---|---|---|"] + ["| " + " | ".join(r) + " |" for r in rows]
    intro = (
        "The random_urdf sets: `tuned` objects were looked at while the grasp synthesis was built; `held-out` ones "
        "(a seeded draw disjoint from every object a test or study tunes on) were not. Mean and worst over the "
        "objects attempted; refused objects are ungraspable before their trials."
    )
    return intro + "\n\n" + "\n".join(lines)
