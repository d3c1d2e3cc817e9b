"""The studies of experiments/studies.yaml and the figures of the changing-speed ones: every setting validates with
enough trials to read a rate from, the tiers are what `make reproduce` promises, the forgetting grids are the ones
asked for, and the success-vs-λ figure converts memory_s to λ."""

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
from dgrasp.spec.grid import load_for_grid
from tests.conftest import EXPERIMENTS

PLAN = reproduce.read_studies()
ALL = PLAN.studies


def _needs_pybullet_data(study) -> bool:
    """A mesh object's URDF is looked up in pybullet_data's folder when the spec is checked."""
    return "object.shape=mesh" in study.sets


@pytest.mark.parametrize(
    "study",
    [pytest.param(s, marks=[pytest.mark.sim] if _needs_pybullet_data(s) else []) for s in ALL],
    ids=[s.out for s in ALL],
)
def test_every_study_validates_and_runs_enough_trials_to_read_a_rate_from(study):
    spec = load_for_grid(EXPERIMENTS / study.spec, study.sets, study.grid)
    points = evaluate.grid_points(spec, study.grid)
    assert points and study.trials >= 25 and study.tier in ("paper", "all", "full")


def test_each_study_has_its_own_folder_and_the_tiers_are_what_the_makefile_promises():
    outs = [s.out for s in ALL]
    assert len(outs) == len(set(outs))
    assert {s.out for s in PLAN.of("paper")} == {
        "paper",
        "fetch-paper",
        "headline/linear-0.5",
        "headline/circular-0.3",
        "headline/sinusoidal-0.3",
        "headline/static",
        "headline/linear-1.0",
    }
    assert set(PLAN.of("paper")) < set(PLAN.of("all")) and not set(PLAN.of("full")) & set(PLAN.of("all"))
    assert {s.trials for s in PLAN.of("full")} == {500} and all(s.out.startswith("full/") for s in PLAN.of("full"))


def test_a_study_with_an_unknown_key_or_too_few_trials_is_refused_naming_the_file_and_the_entry(tmp_path):
    from dgrasp.errors import InputError

    text = reproduce.STUDIES_FILE.read_text()
    bad = tmp_path / "studies.yaml"
    bad.write_text(text.replace("{out: paper, spec: paper.yaml,", "{out: paper, spec: paper.yaml, trails: 3,", 1))
    with pytest.raises(InputError, match=r"studies\[0\]: expected a mapping of .*; got \['trails'\]"):
        reproduce.read_studies(bad)
    bad.write_text(text.replace("trials: 25, tier: paper}", "trials: 3, tier: paper}", 1))
    with pytest.raises(InputError, match=r"studies\[0\] \(paper\): tier 'paper', trials 3"):
        reproduce.read_studies(bad)


def test_the_forgetting_study_covers_every_profile_memory_and_detector_for_both_controllers():
    studies = {s.out: s for s in ALL if s.out.startswith("forgetting/")}
    detector = "predictor.detector=off,cusum"
    for name in ("constant", "step-up", "step-down", "segments", "random"):
        assert "predictor.lam=1.0,0.995,0.98,0.95" in studies[f"forgetting/{name}/lam"].grid
        assert "predictor.memory_s=0.5,1,2" in studies[f"forgetting/{name}/memory"].grid
        assert all(detector in studies[f"forgetting/{name}/{k}"].grid for k in ("lam", "memory", "track"))
        assert "controller.type=track" in studies[f"forgetting/{name}/track"].sets
    step_down = studies["forgetting/step-down/lam"]
    down = load_spec(EXPERIMENTS / step_down.spec, step_down.sets)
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


def test_only_picks_folders_from_every_tier_unless_one_is_named():
    outs = {s.out for s in reproduce.select(PLAN, None, "forgetting/step-up,full/static")}
    assert outs == {f"forgetting/step-up/{k}" for k in ("lam", "memory", "track")} | {"full/static"}
    assert {s.out for s in reproduce.select(PLAN, "paper", "paper")} == {"paper"}
    assert reproduce.select(PLAN, None, None) == PLAN.of("paper")
    with pytest.raises(ValueError, match="--only: no study forgetting in tier paper"):
        reproduce.select(PLAN, "paper", "forgetting")


# the random_urdfs looked at while the grasp's hold criterion was built (dgrasp/planning/hold.py), and those the
# tests name through parameters rather than as object.index=N
DEVELOPED_ON = (42, 48, 252, 262, 463, 471, 500, 525, 543, 577, 583, 608, 624, 649, 745, 809, 823, 875, 918, 927, 968)
# looked at while the hold criterion and the waiting hand's close were tuned and checked (issue 33): the first
# held-out draw (seed 33), whose objects were then tuned on, and the draws of seeds 2024, 4747 and 5151
LOOKED_AT = (
    1,
    34,
    52,
    54,
    77,
    103,
    107,
    124,
    126,
    129,
    136,
    137,
    146,
    148,
    163,
    165,
    177,
    178,
    179,
    193,
    202,
    211,
    214,
    216,
    226,
    231,
    237,
    238,
    239,
    266,
    280,
    281,
    289,
    294,
    298,
    306,
    311,
    334,
    336,
    346,
    348,
    352,
    355,
    358,
    363,
    395,
    402,
    403,
    418,
    420,
    421,
    440,
    443,
    463,
    466,
    479,
    481,
    490,
    492,
    505,
    518,
    531,
    540,
    545,
    546,
    547,
    551,
    571,
    572,
    589,
    601,
    605,
    610,
    615,
    619,
    620,
    626,
    629,
    633,
    646,
    653,
    655,
    659,
    667,
    680,
    697,
    722,
    730,
    732,
    760,
    761,
    763,
    771,
    777,
    788,
    792,
    814,
    816,
    850,
    853,
    867,
    877,
    886,
    902,
    910,
    921,
    925,
    932,
    938,
    939,
    940,
    944,
    957,
    965,
    970,
    971,
    974,
    978,
    983,
    987,
    991,
)
TESTED_ON = (168, 209, 392, 559, 954)


def test_the_held_out_objects_are_a_seeded_draw_disjoint_from_every_tuned_one():
    """objects/random-held-out: 50 indices drawn by seed 34 from the random_urdfs that no study, test or the hold
    criterion's development looked at; every object.index=N written in tests/ and experiments/ is excluded."""
    import re

    from tests.conftest import ROOT

    study = next(s for s in ALL if s.out == "objects/random-held-out")
    held = [int(i) for i in next(g for g in study.grid if g.startswith("object.index=")).split("=")[1].split(",")]
    tuned = {int(k.split()[1]) for k in PLAN.objects if k.startswith("random ")}
    written = set()
    for path in [*(ROOT / "tests").rglob("*.py"), *(ROOT / "experiments").glob("*.yaml")]:
        text = "\n".join(line for line in path.read_text().splitlines() if "objects/random-held-out" not in line)
        for match in re.finditer(r"object\.index=([\d,]+)", text):
            written |= {int(i) for i in match.group(1).split(",") if i}
    excluded = tuned | written | set(DEVELOPED_ON) | set(LOOKED_AT) | set(TESTED_ON)
    pool = [i for i in range(1000) if i not in excluded]
    assert held == sorted(int(i) for i in np.random.default_rng(34).permutation(pool)[:50])
    assert not set(held) & excluded and study.tier == "all" and "controller.type=intercept,track" in study.grid
