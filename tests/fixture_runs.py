"""The fixed set of trial runs that guards refactors: record with `python -m tests.fixture_runs --record`.

Each setting's trials.csv rows (10 trials) are stored under tests/fixtures/trials/, with the platform they were
recorded on (platform.json); test_fixture_runs.py re-runs them and requires identical rows apart from the
wall-clock columns on that platform, and on another the same outcomes with the measured values within TOLERANCE:
numpy's SIMD kernels (sin, cos, exp…) differ in the last bit between CPUs (AVX-512 and AVX2 hosts, measured), and
contact physics grows a last-bit difference in the plan into 0.1 mm differences at the close.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
from pathlib import Path

import pandas as pd

from dgrasp.spec import load_spec

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures" / "trials"
PLATFORM = FIXTURES / "platform.json"
TOLERANCE = (1e-3, 0.02)  # off the recording's platform: |a − b| ≤ 1e-3 (m, s) + 2 % of |a| for a measured value
ANGLE_TOLERANCE = {"yaw_error": 1.0}  # degrees: the cube's yaw at the close on a turntable (measured: ≤ 0.7°)
TRIALS = 10
SETTINGS = {
    "linear-0.1-down": ("linear.yaml", ["path.speed=0.1", "path.direction=-1"]),
    "linear-0.1-up": ("linear.yaml", ["path.speed=0.1", "path.direction=1"]),
    "linear-0.5-down": ("linear.yaml", ["path.speed=0.5", "path.direction=-1"]),
    "linear-0.5-up": ("linear.yaml", ["path.speed=0.5", "path.direction=1"]),
    "circular-0.2": ("circular.yaml", ["path.speed=0.2"]),
    "sinusoidal-0.2": ("sinusoidal.yaml", ["path.speed=0.2"]),
    "camera-linear-0.1": ("linear.yaml", ["path.speed=0.1", "observer.type=camera", "observer.noise_std=0"]),
    "paper-panda": ("paper.yaml", []),
    "paper-fetch": ("paper.yaml", ["robot=fetch"]),
    "linear-0.3-track": ("linear.yaml", ["path.speed=0.3", "controller.type=track"]),
    "akinola": ("akinola.yaml", []),  # a belt posed per trial: the t_pose plane
}


def spec_of(name: str):
    file, sets = SETTINGS[name]
    return load_spec(ROOT / "experiments" / file, sets)


def run_setting(name: str, trials: int = TRIALS, reuse_world: bool = True) -> pd.DataFrame:
    """The setting's rows; recordings use a new World per trial (comparisons reuse them, as evaluations do)."""
    from dgrasp.trial.run import run_trial

    spec = spec_of(name)
    return pd.DataFrame([run_trial(spec, i, reuse_world=reuse_world).row() for i in range(trials)])


SWEEP_YS = (0.4, 0.2, 0.0, -0.2, -0.4)


def run_sweep_fixture() -> pd.DataFrame:
    from dgrasp.tpose.sweep import run_sweep

    return run_sweep(load_spec(ROOT / "experiments" / "tpose.yaml"), list(SWEEP_YS), workers=1)


def wall_clock_columns() -> tuple[str, ...]:
    from dgrasp.runs.tables import wall_clock_columns

    return tuple(c for cols in wall_clock_columns().values() for c in cols)


def platform_fingerprint() -> dict:
    """What decides the last bits of a trial: the CPU's instruction set as numpy dispatches on it, and the versions."""
    from importlib.metadata import version

    import numpy as np
    from numpy._core._multiarray_umath import __cpu_features__

    return {
        "machine": platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pybullet": version("pybullet"),
        "cpu_features": sorted(name for name, on in __cpu_features__.items() if on),
    }


def recorded_here() -> bool:
    """True when the fixtures were recorded on a platform with this fingerprint (then rows must be identical)."""
    return PLATFORM.is_file() and json.loads(PLATFORM.read_text()) == platform_fingerprint()


def _close(column: str, a, b) -> bool:
    """Equal, or both measured numbers (not ints: counts stay exact) within TOLERANCE (ANGLE_TOLERANCE's columns:
    within that many degrees)."""
    if isinstance(a, bool | str) or isinstance(b, bool | str) or not (isinstance(a, float) or isinstance(b, float)):
        return False
    atol, rtol = TOLERANCE
    if column in ANGLE_TOLERANCE:
        atol, rtol = ANGLE_TOLERANCE[column], 0.0
    return abs(float(a) - float(b)) <= atol + rtol * abs(float(a))


def differences(expected: pd.DataFrame, actual: pd.DataFrame, exact: bool = True) -> list[str]:
    """Cells that differ, apart from the wall-clock columns (NaN equals NaN); with exact=False a measured value
    within TOLERANCE counts as equal (outcomes, reasons and counts must still be identical)."""
    out = []
    skip = set(wall_clock_columns())
    cols = [c for c in expected.columns if c not in skip]
    missing = [c for c in cols if c not in actual.columns]
    if missing:
        return [f"missing columns {missing}"]
    for i in range(len(expected)):
        for c in cols:
            a, b = expected.at[i, c], actual.at[i, c]
            same = (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)) or a == b
            if not same and not (pd.isna(a) and pd.isna(b)) and (exact or not _close(c, a, b)):
                out.append(f"trial {i} {c}: {a!r} -> {b!r}")
    return out


TABLE_SPECS = (  # the settings whose t_pose tables the tests use (one table per distinct table key)
    ("smoke.yaml", ()),
    ("paper.yaml", ()),
    ("paper.yaml", ("robot=fetch",)),
    ("tpose.yaml", ("arm.hover=0.25",)),
    ("tpose.yaml", ("robot=fetch", "arm.hover=0.25")),
)


def build_tables() -> None:
    """Build the t_pose tables of TABLE_SPECS into tests/fixtures/tables/ (as the auto cache names them)."""
    import os

    from dgrasp.tpose.cache import line_table

    target = ROOT / "tests" / "fixtures" / "tables"
    os.environ["DGRASP_CACHE"] = str(target.parent / "cache-build")
    for file, sets in TABLE_SPECS:
        line_table(load_spec(ROOT / "experiments" / file, sets), workers=2)
    built = target.parent / "cache-build" / "tpose"
    target.mkdir(exist_ok=True)
    for path in built.iterdir():
        path.replace(target / path.name)
    built.rmdir()
    built.parent.rmdir()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--record", action="store_true", help="write the fixtures (else compare)")
    parser.add_argument("--tables", action="store_true", help="rebuild the t_pose tables the tests use")
    parser.add_argument("names", nargs="*", default=[*SETTINGS, "tpose"])
    args = parser.parse_args(argv)
    if args.tables:
        build_tables()
        return 0
    bad = 0
    for name in args.names:
        frame = run_sweep_fixture() if name == "tpose" else run_setting(name, reuse_world=not args.record)
        path = FIXTURES / f"{name}.csv"
        if args.record:
            FIXTURES.mkdir(parents=True, exist_ok=True)
            frame.to_csv(path, index=False, lineterminator="\n")
            PLATFORM.write_text(json.dumps(platform_fingerprint(), indent=1) + "\n")
            print(f"{name}: {len(frame)} rows recorded")
        else:
            diff = differences(
                pd.read_csv(path, keep_default_na=False, na_values=[""]),
                pd.read_csv(
                    __import__("io").StringIO(frame.to_csv(index=False)), keep_default_na=False, na_values=[""]
                ),
                exact=recorded_here(),
            )
            bad += bool(diff)
            print(f"{name}: {'identical' if not diff else f'{len(diff)} differences'}")
            for line in diff[:10]:
                print("   ", line)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
