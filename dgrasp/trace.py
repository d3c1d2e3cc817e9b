"""`dgrasp trace`: the object's measured motion on its carrier, with no grasp, beside the path it should follow."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from dgrasp.results import RunFolder, atomic_write_csv
from dgrasp.spec import ExperimentSpec

COLUMNS = ["t", "x", "y", "z", "yaw", "x_ref", "y_ref"]


def trace(spec: ExperimentSpec, duration: float, start_offset: float = 0.0, every: int = 1) -> pd.DataFrame:
    """Run the world (arm parked at its ready pose) for `duration` sim seconds from t = 0; one row per step."""
    from dgrasp.sim.world import World, WorldError

    rows = []
    with World(spec, start_offset=start_offset) as world:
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
    return pd.DataFrame(rows, columns=COLUMNS)


def run_to_folder(spec: ExperimentSpec, duration: float, out_dir: Path) -> pd.DataFrame:
    run = RunFolder(out_dir, "trace", spec).start()
    frame = trace(spec, duration)
    atomic_write_csv(Path(out_dir) / "trace.csv", frame)
    run.finish("ok", rows=len(frame), duration=duration)
    return frame


def summary_text(frame: pd.DataFrame) -> str:
    if frame.empty:
        return "trace: no samples"
    dev = np.hypot(frame["x"] - frame["x_ref"], frame["y"] - frame["y_ref"])
    dist = np.hypot(np.diff(frame["x"]), np.diff(frame["y"])).sum()
    speed = dist / (frame["t"].iloc[-1] - frame["t"].iloc[0]) if len(frame) > 1 else float("nan")
    return (
        f"trace: {len(frame)} samples over {frame['t'].iloc[-1]:.2f} s; mean speed {speed:.4f} m/s; "
        f"deviation from the path: RMS {np.sqrt(np.mean(dev**2)) * 1000:.2f} mm, max {dev.max() * 1000:.2f} mm; "
        f"z range {(frame['z'].max() - frame['z'].min()) * 1000:.2f} mm"
    )
