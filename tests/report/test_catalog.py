"""The data layer of plots and report: run folders in, labelled and classified tables out."""

import json
import math
import shutil
from pathlib import Path

import pytest

from dgrasp.report import catalog
from tests.conftest import ROOT

FIXTURES = Path(__file__).parents[1] / "fixtures" / "plots"
RESULTS = ROOT / "results"
CAMERA = "observer.type=camera, observer.noise_std=0, observer.rate_hz=30"


@pytest.fixture(scope="module")
def committed():
    return catalog.find_sources([RESULTS])


def test_the_camera_linear_label_names_every_key_that_differs(committed):
    summary = catalog.combine(committed, "summary")
    camera = summary[summary["source"] == "camera-linear"]
    assert list(camera["setting"]) == [f"camera-linear 0.1 m/s, {CAMERA}", f"camera-linear 0.3 m/s, {CAMERA}"]
    assert list(camera["geometry"]) == ["dgrasp", "dgrasp"]


def test_labels_name_the_run_without_repeating_it(committed):
    summary = catalog.combine(committed, "summary")
    labels = summary.groupby(summary["source"] + "|" + summary["speed"].astype(str))["setting"].apply(set)
    both = ("intercept", "track")
    assert labels["circular|0.1"] == {f"circular 0.1 m/s, controller.type={c}" for c in both}
    assert labels["paper|0.1"] == {f"paper (linear) 0.1 m/s, controller.type={c}" for c in both}
    assert labels["fetch-paper|0.1"] == {
        f"fetch-paper (linear) 0.1 m/s, controller.type={c}, robot=fetch" for c in both
    }
    assert set(summary.loc[summary["source"] == "ablations/lambda", "setting"]) == {
        f"ablations/lambda (linear) 0.3 m/s, predictor.lam={lam}" for lam in ("0.9", "0.98", "1")
    }
    families = set(summary["family"])
    assert {f"circular, controller.type={c}" for c in both} <= families
    assert not [f for f in families if "circular: circular" in f]


def test_labels_fall_back_to_the_grid_without_argv(tmp_path):
    shutil.copytree(RESULTS / "camera-linear", tmp_path / "camera-linear")
    run = tmp_path / "camera-linear" / "run.json"
    data = json.loads(run.read_text())
    del data["argv"]
    run.write_text(json.dumps(data))
    (source,) = catalog.find_sources([tmp_path / "camera-linear"])
    assert source.run == catalog.RunInfo(command="evaluate", tier="all") and not source.run.recorded
    labels = catalog.setting_labels(source.summary, True, source)
    assert list(labels) == ["camera-linear 0.1 m/s", "camera-linear 0.3 m/s"]
    run.unlink()
    (source,) = catalog.find_sources([tmp_path / "camera-linear"])
    assert source.run == catalog.RunInfo()


def test_labels_of_a_bare_csv_have_no_run():
    summary = catalog.read_table(FIXTURES / "linear" / "summary.csv", "summary")
    assert list(catalog.setting_labels(summary)) == ["linear 0.1 m/s", "linear 0.2 m/s"]


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (
            ["dgrasp", "evaluate", "experiments/paper.yaml", "--set", "robot=fetch", "--grid=path.speed=0.1,0.3"],
            catalog.RunInfo("evaluate", "paper.yaml", (("robot", "fetch"),), ("path.speed=0.1,0.3",)),
        ),
        (["/x/dgrasp/reproduce.py", "--workers", "2"], catalog.RunInfo()),
        (
            ["python", "-m", "dgrasp", "sweep-tpose", "/abs/tpose.yml", "--set=arm.hover=0.4"],
            catalog.RunInfo(None, "tpose.yml", (("arm.hover", "0.4"),), ()),
        ),
    ],
)
def test_parse_argv(argv, expected):
    assert catalog.parse_argv(argv) == expected


def test_paper_geometry_from_the_resolved_spec(committed):
    by_label = {s.label: s for s in committed}
    paper, linear = by_label["paper"].spec, by_label["linear"].spec
    assert catalog.geometry_differences(paper) == []
    assert catalog.geometry_differences(paper, {"path.speed": 0.3}) == ["path.speed=0.3 (paper: 0.1)"]
    assert catalog.layout_differences(paper, {"path.speed": 0.3}) == []
    assert catalog.geometry_differences(linear) == ["path start y=0.7 (paper: 0.4)", "arm.hover=0.25 (paper: 0.5)"]
    assert catalog.geometry_differences({"path": {"type": "linear"}})[0] == "path.x=not recorded (paper: 0.6)"
    assert catalog.geometry_differences(None)[0] == "spec.yaml not recorded"
    assert [catalog.sweep_geometry(by_label[s])[0] for s in ("tpose", "tpose-fetch")] == ["paper", "paper"]


def test_trials_to_exceed_is_the_first_all_success_count_above_the_rate():
    n = catalog.trials_to_exceed(0.96)
    assert n == 93
    assert catalog.wilson_interval(n, n)[0] > 0.96 >= catalog.wilson_interval(n - 1, n - 1)[0]
    with pytest.raises(ValueError, match="rate 1"):
        catalog.trials_to_exceed(1)


def test_wilson_interval_is_the_textbook_score_interval():
    """Against the closed form (Wilson 1927) written out here, and the published 24/25 and 25/25 bounds."""
    z = 1.959964  # the normal's 97.5 % quantile, to the 7 figures dgrasp uses

    def wilson(k, n):
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        return centre - half, centre + half

    for k, n in ((0, 1), (2, 3), (3, 4), (24, 25), (25, 25), (7, 100), (497, 500)):
        assert catalog.wilson_interval(k, n) == pytest.approx(wilson(k, n), abs=1e-12)
    assert [round(v, 4) for v in catalog.wilson_interval(24, 25)] == [0.8046, 0.9929]
    assert round(catalog.wilson_interval(25, 25)[0], 4) == 0.8668


def test_the_random_urdf_sets_give_mean_worst_and_distribution_of_the_objects_attempted(tmp_path):
    """A held-out run (its label says so) and a tuned one: mean and worst over the objects attempted, refused ones
    counted apart, the objects binned by success rate."""
    import pandas as pd

    from dgrasp.report.catalog.object_rows import random_sets_rows
    from dgrasp.report.catalog.sources import Source

    summary = pd.DataFrame(
        {
            "object.index": [5, 6, 7, 8],
            "controller.type": ["track"] * 4,
            "path": ["linear"] * 4,
            "speed": [0.2] * 4,
            "trials": [10] * 4,
            "successes": [10, 9, 0, 5],
            "failures": ["", "dropped: 1", "ungraspable: 10", "dropped: 5"],
        }
    )
    spec = {"object": {"shape": "random_urdf", "index": 5, "scale": 0.6}}
    held = Source(tmp_path, "objects/random-held-out", summary=summary, spec=spec)
    tuned = Source(tmp_path, "objects/random-linear", summary=summary.head(1), spec=spec)
    rows = random_sets_rows([held, tuned])
    assert rows[0] == (
        "objects/random-held-out",
        "held-out",
        "track",
        "3 / 4",
        "1",
        f"{(1.0 + 0.9 + 0.5) / 3:.1%}",
        "008: 50%",
        "100 % 1, 90–99 % 1, 50–79 % 1",
    )
    assert rows[1][1] == "tuned" and rows[1][5] == "100.0%"
