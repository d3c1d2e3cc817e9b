import math
from pathlib import Path

import pandas as pd
import pytest

from dgrasp import plots, report

FIXTURES = Path(__file__).parent / "fixtures" / "plots"


@pytest.fixture(scope="module")
def sources():
    return plots.find_sources([FIXTURES])


@pytest.fixture
def readme(tmp_path, sources):
    figures = tmp_path / "results" / "figures"
    figures.mkdir(parents=True)
    for stem in ("trial_topdown_linear", "fig5_offset", "fig4_tpose"):
        (figures / f"{stem}.png").write_bytes(b"")
        (figures / f"{stem}.pdf").write_bytes(b"")
    path = report.write_results_readme(sources, figures, tmp_path / "results" / "README.md", extra="Ran on 2 cores.")
    return path.read_text()


def table_rows(text: str, first_header: str) -> list[list[str]]:
    """The body rows of the markdown table whose first header cell is `first_header`."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header} |"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split(" | ")])
    return rows


def verdicts(text: str) -> dict[str, str]:
    return {row[0]: row[3] for row in table_rows(text, "quantity")}


def test_readme_lists_every_summary_row(readme):
    rows = table_rows(readme, "run")
    assert [r[:4] for r in rows] == [
        ["circular", "circular 0.1 m/s", "3", "1/3 = 0.33 [0.06, 0.79]"],
        ["linear", "linear 0.1 m/s", "3", "3/3 = 1.00 [0.44, 1.00]"],
        ["linear", "linear 0.2 m/s", "3", "2/3 = 0.67 [0.21, 0.94]"],
    ]
    assert [r[4:] for r in rows] == [
        ["9.00", "6.7", "missed: 1; no_feasible_intercept: 1"],
        ["8.03 ± 0.15", "1.0", "none"],
        ["6.20 ± 0.28", "2.5", "missed: 1"],
    ]


def test_readme_verdicts_follow_the_numbers(readme):
    assert verdicts(readme) == {
        "t_pose mean (s)": "comparable",  # 2.92 measured
        "t_pose offset, actual − estimate: mean / max (s)": "behind",  # 0.182 > 0.118
        "IK time per point (s)": "ahead",  # 0.048 wall < 0.094
        "success — linear 0.1 m/s": "comparable",  # 0.96 inside [0.44, 1.00]
        "grasp time (s) — linear 0.1 m/s": "behind",  # 8.03 > 7.2
    }


def test_readme_embeds_figures_relative_to_itself_in_order(readme):
    links = [line for line in readme.splitlines() if line.startswith("![")]
    assert [link.split("](")[1].split(")")[0] for link in links] == [
        "figures/fig4_tpose.png",
        "figures/fig5_offset.png",
        "figures/trial_topdown_linear.png",
    ]
    assert "([PDF](figures/fig4_tpose.pdf))" in links[0]
    assert "### Top-down view of one trial (linear)" in readme


def test_readme_is_deterministic(tmp_path, sources, readme):
    again = report.readme_text(sources, tmp_path / "results" / "figures", tmp_path / "results", "Ran on 2 cores.")
    assert again == readme
    assert "Ran on 2 cores." in readme and str(tmp_path) not in readme


def test_faster_grasps_are_ahead():
    summary = pd.DataFrame(
        {
            "path": ["linear"],
            "speed": [0.1],
            "trials": [25],
            "successes": [25],
            "success_rate": [1.0],
            "success_low95": [0.87],
            "success_high95": [1.0],
            "grasp_time_mean": [5.0],
            "grasp_time_std": [0.2],
            "pred_error_mean": [0.001],
            "failures": [""],
        }
    )
    rows = {c.quantity: c for c in report.comparisons([plots.Source(Path("run"), "run", summary=summary)])}
    assert rows["grasp time (s) — run: linear 0.1 m/s"].verdict == "ahead"
    assert rows["success — run: linear 0.1 m/s"].verdict == "comparable"  # 0.96 is inside [0.87, 1.00]


def test_no_run_at_the_paper_setting_says_so():
    summary = pd.DataFrame({"path": ["circular"], "speed": [0.2], "trials": [5], "successes": [5]})
    summary["grasp_time_mean"] = 6.0
    rows = report.setting_comparisons(summary)
    assert [c.verdict for c in rows] == ["no data", "no data"]
    assert rows[0].measured == "no run at linear, 0.1 m/s"


@pytest.mark.parametrize(
    ("measured", "expected"), [(7.2, "comparable"), (7.9, "comparable"), (8.0, "behind"), (6.0, "ahead")]
)
def test_time_verdict(measured, expected):
    assert report.time_verdict(measured, 7.2) == expected


def test_time_verdict_without_data():
    assert report.time_verdict(math.nan, 7.2) == "no data"


@pytest.mark.parametrize(
    ("successes", "trials", "paper", "expected"),
    [(24, 25, 0.96, "comparable"), (10, 25, 0.96, "behind"), (25, 25, 0.5, "ahead"), (0, 0, 0.96, "no data")],
)
def test_rate_verdict(successes, trials, paper, expected):
    assert report.rate_verdict(successes, trials, paper) == expected


def test_wilson_interval_matches_the_summary_fixture():
    low, high = report.wilson_interval(2, 3)
    assert (round(low, 4), round(high, 4)) == (0.2077, 0.9385)


def test_settings_behind_the_paper_are_listed():
    summary = pd.DataFrame(
        {
            "path": ["linear", "circular"],
            "speed": [0.1, 0.5],
            "trials": [25, 25],
            "successes": [25, 3],
            "success_rate": [1.0, 0.12],
            "success_low95": [0.87, 0.04],
            "success_high95": [1.0, 0.30],
            "failures": ["", "dropped: 22"],
        }
    )
    text = report.shortfalls(plots.combine([plots.Source(Path("run"), "run", summary=summary)], "summary"))
    assert "circular 0.5 m/s: 3/25" in text and "dropped: 22" in text
    assert "linear 0.1" not in text
