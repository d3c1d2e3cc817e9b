"""`dgrasp trace`: the object's measured motion on its carrier, with no grasp, beside the path it should follow."""

from __future__ import annotations

import numpy as np
import pandas as pd

from dgrasp.spec import ExperimentSpec

COLUMNS = ["t", "x", "y", "z", "yaw", "x_ref", "y_ref", "speed", "speed_ref"]
CHANGE_GUARD = 0.15  # s: the summary compares speeds this far away from every instant of change of the profile
SPEED_WINDOW = 0.05  # s: speeds are measured as displacement over this window, centred (a cube's contact jitters)


def trace(
    spec: ExperimentSpec, duration: float, start_offset: float = 0.0, every: int = 1, trial: int = 0
) -> pd.DataFrame:
    """Run the world (arm parked at its ready pose) for `duration` sim seconds from t = 0; one row per step.

    `speed` is the object's measured speed in the table plane (m/s: its displacement over SPEED_WINDOW, centred;
    NaN within half a window of either end), `speed_ref` the path's, measured the same way on the path's positions;
    the path's random draws are trial `trial`'s (dgrasp.trial.env.world_rng)."""
    from dgrasp.sim.world import World, WorldError
    from dgrasp.trial.env import world_rng

    rows = []
    with World(spec, start_offset=start_offset, path_rng=world_rng(spec, trial)) as world:
        world.arm.reset(world.model.ready)
        world.run_until(0.0)
        n = 0
        while world.t < duration - 1e-9:
            try:
                world.step()
            except WorldError:
                break
            n += 1
            if n % every:
                continue
            s = world.object_state()
            x_ref, y_ref = world.path.position(s.t)
            rows.append((s.t, *s.position, s.yaw, float(x_ref), float(y_ref)))
        run = world.path.profile.run
        changes = run.changes(duration) if run is not None else np.array([])
    frame = pd.DataFrame(rows, columns=COLUMNS[:-2])
    half = max(1, round(SPEED_WINDOW / 2 * spec.sim.rate_hz / every))
    frame["speed"] = _windowed_speed(frame, "x", "y", half)
    frame["speed_ref"] = _windowed_speed(frame, "x_ref", "y_ref", half)
    frame.attrs["changes"] = [float(c) for c in changes]
    return frame


def _windowed_speed(frame: pd.DataFrame, x: str, y: str, half: int) -> np.ndarray:
    """|p(i + half) − p(i − half)| / (t(i + half) − t(i − half)) per row (m/s); NaN near the ends."""
    out = np.full(len(frame), np.nan)
    if len(frame) > 2 * half:
        p, t = frame[[x, y]].to_numpy(), frame["t"].to_numpy()
        dist = np.linalg.norm(p[2 * half :] - p[: -2 * half], axis=1)
        out[half:-half] = dist / (t[2 * half :] - t[: -2 * half])
    return out


def away_from_changes(frame: pd.DataFrame, guard: float = CHANGE_GUARD) -> np.ndarray:
    """Rows at least `guard` seconds from every instant of change of the profile (a modulated speed changes all
    the time: only its start is guarded)."""
    t = frame["t"].to_numpy()
    keep = np.ones(len(t), bool)
    for c in frame.attrs.get("changes", []):
        keep &= np.abs(t - c) >= guard
    return keep


def summary_text(frame: pd.DataFrame) -> str:
    if frame.empty:
        return "trace: no samples"
    dev = np.hypot(frame["x"] - frame["x_ref"], frame["y"] - frame["y_ref"])
    dist = np.hypot(np.diff(frame["x"]), np.diff(frame["y"])).sum()
    speed = dist / (frame["t"].iloc[-1] - frame["t"].iloc[0]) if len(frame) > 1 else float("nan")
    keep = away_from_changes(frame) & np.isfinite(frame["speed"].to_numpy())
    nominal = float(frame["speed_ref"].abs().max())
    gap = np.abs(frame["speed"] - frame["speed_ref"])[keep]
    follows = (
        f"; measured speed vs the profile's, {CHANGE_GUARD:g} s away from its {len(frame.attrs.get('changes', []))} "
        f"changes: max {gap.max() / nominal * 100:.2f} % of the top speed"
        if len(gap) and nominal > 0
        else ""
    )
    return (
        f"trace: {len(frame)} samples over {frame['t'].iloc[-1]:.2f} s; mean speed {speed:.4f} m/s; "
        f"deviation from the path: RMS {np.sqrt(np.mean(dev**2)) * 1000:.2f} mm, max {dev.max() * 1000:.2f} mm; "
        f"z range {(frame['z'].max() - frame['z'].min()) * 1000:.2f} mm{follows}"
    )
