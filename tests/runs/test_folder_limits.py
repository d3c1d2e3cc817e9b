"""The committed speed studies as a reviewer would check them: both controllers at every speed, every trial within
the joints' velocity and acceleration tolerance (tests/limits.py), and from a clean tree."""

import json

import pandas as pd
import pytest

from tests.conftest import ROOT
from tests.limits import A_TOL, V_TOL

RESULTS = ROOT / "results"
SPEED_STUDIES = ("paper", "fetch-paper", "linear", "linear-fast", "circular", "sinusoidal")
# Trials known to break the acceleration tolerance, each with its measured cause; the test fails if one of them is
# fixed (remove it here) or another one appears.
KNOWN_OVER: dict[tuple, str] = {}  # none since online trajectories keep 0.01 rad inside joint ranges (dgrasp/otg.py)


@pytest.mark.parametrize("study", SPEED_STUDIES)
def test_every_committed_trial_keeps_the_joints_within_their_limits(study):
    trials = pd.read_csv(RESULTS / study / "trials.csv")
    moved = trials.dropna(subset=["peak_qd_ratio", "peak_qdd_ratio"])
    assert len(moved) > 0.5 * len(trials)  # most trials move the arm (a refused plan moves nothing)
    assert moved["peak_qd_ratio"].max() <= V_TOL, moved.loc[moved["peak_qd_ratio"].idxmax()].to_dict()
    over = moved[moved["peak_qdd_ratio"] > A_TOL]
    columns = (over["controller.type"], over["speed"], over["trial"])
    found = {(study, c, float(v), int(i)) for c, v, i in zip(*columns, strict=True)}
    assert found == {key for key in KNOWN_OVER if key[0] == study}


@pytest.mark.parametrize("study", SPEED_STUDIES)
def test_both_controllers_run_at_every_speed_from_a_clean_tree(study):
    summary = pd.read_csv(RESULTS / study / "summary.csv")
    by_speed = summary.groupby("speed")["controller.type"].apply(set)
    assert all(controllers == {"intercept", "track"} for controllers in by_speed), by_speed.to_dict()
    assert (summary["trials"] == 25).all()
    git = json.loads((RESULTS / study / "run.json").read_text())["git"]
    assert git["commit"] and git["dirty"] is False
