"""The studies of changing speeds (dgrasp/reproduce.py) and their figures: every setting validates, the grids are
the ones the issue asks for, the controller is a grid key, and the success-vs-λ figure converts memory_s to λ."""

import math

import numpy as np
import pandas as pd
import pytest
from matplotlib.container import ErrorbarContainer

from dgrasp import reproduce
from dgrasp.report import catalog, plots
from dgrasp.report.catalog import Source
from dgrasp.runs import batch as evaluate
from dgrasp.spec import load_spec
from tests.conftest import EXPERIMENTS

NEW = [s for s in reproduce.STUDIES if s.out.startswith(("forgetting/", "akinola/"))]


@pytest.mark.parametrize("study", NEW, ids=[s.out for s in NEW])
def test_every_setting_of_the_new_studies_validates_and_stays_a_cheap_screen(study):
    spec = load_spec(EXPERIMENTS / study.spec, study.sets)
    points = evaluate.grid_points(spec, study.grid)
    assert len(points) >= 2 and study.trials == reproduce.SCREEN_TRIALS
    assert len({p.spec.controller.type for p in points}) == (2 if study.out.startswith("akinola/") else 1)


def test_the_forgetting_study_covers_every_profile_memory_and_detector_for_both_controllers():
    studies = {s.out: s for s in NEW if s.out.startswith("forgetting/")}
    for name in ("constant", "step-up", "step-down", "segments", "random"):
        assert reproduce.LAMBDAS in studies[f"forgetting/{name}/lam"].grid
        assert reproduce.MEMORIES in studies[f"forgetting/{name}/memory"].grid
        assert all(reproduce.DETECTOR in studies[f"forgetting/{name}/{k}"].grid for k in ("lam", "memory", "track"))
        assert "controller.type=track" in studies[f"forgetting/{name}/track"].sets
    down = load_spec(EXPERIMENTS / "profiles.yaml", reproduce.PROFILE_STUDIES["step-down"][1])
    assert (down.path.speed, down.path.profile.to, down.path.profile.at) == (0.3, 0.1, (0.3, 1.5))


def summary(grid_key, values, rates):
    rows = []
    for value, detector, ok in zip(values, ["off", "cusum"] * len(values), rates, strict=False):
        rows.append(
            {
                grid_key: value,
                "predictor.detector": detector,
                "path": "linear",
                "speed": 0.1,
                "trials": 25,
                "successes": round(25 * ok),
                "success_rate": ok,
                "success_low95": max(0.0, ok - 0.1),
                "success_high95": min(1.0, ok + 0.1),
            }
        )
    return pd.DataFrame(rows)


def test_the_success_vs_lambda_figure_reads_memory_in_seconds_at_the_observer_rate(tmp_path):
    spec = {
        "observer": {"rate_hz": 60.0},
        "path": {"speed": 0.1, "profile": {"type": "step", "at": [0.3, 1.5], "to": 0.3}},
    }
    lam = Source(tmp_path, "lam", summary=summary("predictor.lam", [1.0, 0.98], [0.1, 1.0]), spec=spec)
    mem = Source(tmp_path, "mem", summary=summary("predictor.memory_s", [0.5, 2.0], [0.9, 1.0]), spec=spec)
    table = catalog.forgetting_table([lam, mem])
    assert list(table["profile"].unique()) == ["step 0.1 → 0.3 m/s at 0.3–1.5 s"]
    assert np.allclose(table["lam"], [1.0, 0.98, math.exp(-1 / 30), math.exp(-1 / 120)])
    assert list(table["memory"]) == ["lam", "lam", "memory_s", "memory_s"]
    fig = plots.plot_success_vs_forgetting(table)
    (ax,) = fig.axes
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    assert len(bars) == 4 and ax.get_ylim() == (0, 1.05)
    assert "forgetting/" not in ax.get_title() and "step 0.1" in ax.get_title()
    assert "success_vs_forgetting" in [s for s, _ in plots.figure_plan([lam, mem])]
