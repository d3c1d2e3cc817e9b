"""`make reproduce-full`: the headline settings for every controller, checked as a batch checks them before its
first trial, and run end to end on one trial each of two of them."""

import pandas as pd
import pytest

from dgrasp import reproduce
from dgrasp.registry import BUILTIN
from dgrasp.runs import batch as evaluate

CONTROLLERS = tuple(BUILTIN["controller"])


FULL = reproduce.read_studies().of("full")


def test_the_full_profile_is_the_headline_settings_for_every_controller():
    studies = FULL
    assert {s.trials for s in studies} == {500}
    assert {(s.spec, s.sets) for s in studies} == {
        ("paper.yaml", ("path.speed=0.1",)),
        ("paper.yaml", ("robot=fetch", "path.speed=0.1")),
        ("linear.yaml", ("path.speed=0.5",)),
        ("circular.yaml", ("path.speed=0.3",)),
        ("sinusoidal.yaml", ("path.speed=0.3",)),
        ("static.yaml", ()),
    }
    assert {s.grid for s in studies} == {("controller.type=" + ",".join(CONTROLLERS),)}
    for study in studies:
        points = reproduce.study_points(study)
        assert [p.spec.controller.type for p in points] == list(CONTROLLERS)
        assert evaluate.convergence_warnings(points) == []


@pytest.mark.sim
def test_every_headline_setting_comes_within_reach():
    for study in FULL:
        evaluate.check_feasible(reproduce.study_points(study), workers=1)


@pytest.mark.sim
def test_reproduce_full_runs_its_studies_and_writes_the_readme(tmp_path):
    only = "full/linear-0.5,full/paper"  # the cheapest two: the circle estimates ω at every few observations
    assert (
        reproduce.main(["--tier", "full", "--trials", "1", "--only", only, "--workers", "1", "--out", str(tmp_path)])
        == 0
    )
    for out in only.split(","):
        summary = pd.read_csv(tmp_path / out / "summary.csv")
        assert len(summary) == len(CONTROLLERS) and (summary["trials"] == 1).all()
        assert {"success_rate", "grasp_time_mean", "controller.type"} <= set(summary.columns)
    readme = (tmp_path / "README.md").read_text()
    assert "full/linear-0.5" in readme and "95 %" in readme


def test_the_readme_reports_powered_settings_with_their_intervals():
    from dgrasp.report.readme import powered_section

    base = {"grasp_time_mean": 2.1, "grasp_time_std": 0.1, "pred_error_mean": 0.002, "failures": ""}
    summary = pd.DataFrame(
        [
            {**base, "source": "full/linear-0.5", "setting": "linear 0.5 m/s", "trials": 500, "successes": 497},
            {**base, "source": "linear", "setting": "linear 0.3 m/s", "trials": 25, "successes": 25},
        ]
    )
    text = powered_section(summary)
    assert "497/500" in text and "[0.98, 1.00]" in text and "0.992" in text and "381 trials" in text
    assert "linear 0.3 m/s" not in text
    assert powered_section(summary[summary["trials"] < 100]) is None


def test_measured_costs_lists_each_run_folder_in_the_order_it_ran(tmp_path):
    import json

    for name, start, end in (("b", "00:00:10", "00:01:40"), ("a/c", "00:00:00", "00:00:09")):
        (tmp_path / name).mkdir(parents=True)
        info = {"start": f"2026-12-21T{start}+00:00", "end": f"2026-12-21T{end}+00:00", "points": 2, "trials": 25}
        (tmp_path / name / "run.json").write_text(json.dumps(info))
    (tmp_path / "unfinished").mkdir()
    (tmp_path / "unfinished" / "run.json").write_text(json.dumps({"start": "2026-12-21T00:02:00+00:00"}))
    lines = reproduce.measured_costs(tmp_path).splitlines()
    assert lines[2:] == [
        "| a/c | 2 | 25 | 9 |",
        "| b | 2 | 25 | 90 |",
        "| all runs | | | 99 (first start to last end: 100) |",
    ]


@pytest.mark.sim
def test_the_pictures_are_the_same_bytes_on_one_or_two_workers(tmp_path, monkeypatch):
    """Two forked workers first (nothing cached in this process yet), then one: the same files and lines."""
    from dgrasp.render import pictures

    monkeypatch.setattr(pictures, "ANIMATIONS", ())  # the GIFs take seconds each; the scene and objects suffice
    objects = reproduce.read_studies().objects
    named = {"cuboid": objects["cuboid"], "duck": objects["duck"]}
    lines = {n: pictures.draw_pictures(tmp_path / str(n), n, named) for n in (2, 1)}
    assert [line.replace(str(tmp_path / "2"), "DIR") for line in lines[2]] == [
        line.replace(str(tmp_path / "1"), "DIR") for line in lines[1]
    ]
    assert lines[1] == [f"{tmp_path / '1' / 'figures' / name} written" for name in ("scene.png", "objects.png")]
    for name in ("scene.png", "objects.png", "objects.pdf"):
        assert (tmp_path / "1" / "figures" / name).read_bytes() == (tmp_path / "2" / "figures" / name).read_bytes()


def test_bad_input_to_reproduce_is_one_line_and_exit_2(tmp_path):
    """reproduce runs outside the dgrasp command line: its refusals are one line all the same, never a traceback."""
    import subprocess
    import sys

    results = tmp_path / "results"
    results.write_text("a file where the results folder belongs\n")
    done = subprocess.run(
        [sys.executable, "-m", "dgrasp.reproduce", "--only", "paper", "--out", str(results), "--trials", "1"],
        capture_output=True,
        text=True,
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert str(results) in lines[0]
