import math
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from dgrasp.failures import REASONS, markdown_list
from dgrasp.report import catalog
from dgrasp.report import readme as report
from dgrasp.report.compare import power_note, rate_verdict, time_verdict
from tests.conftest import ROOT

FIXTURES = Path(__file__).parents[1] / "fixtures" / "plots"
COMPUTE_COST = Path(__file__).parents[1] / "fixtures" / "compute-cost"
RESULTS = ROOT / "results"
CONTROLLERS = ("intercept", "track")
CAMERA_LINEAR_03 = "camera-linear 0.3 m/s, observer.type=camera, observer.noise_std=0, observer.rate_hz=30"


def _committed_trials(folder: str) -> int:
    """Trials per setting of a committed run folder."""
    return int(pd.read_csv(RESULTS / folder / "summary.csv")["trials"].iloc[0])


@pytest.fixture(scope="module")
def sources():
    return catalog.find_sources([FIXTURES])


@pytest.fixture(scope="module")
def committed():
    return catalog.find_sources([RESULTS])


@pytest.fixture
def readme(tmp_path, sources):
    figures = tmp_path / "results" / "figures"
    figures.mkdir(parents=True)
    for stem in ("trial_topdown_linear", "fig5_offset", "fig4_tpose", "stale_figure"):
        (figures / f"{stem}.png").write_bytes(b"")
        (figures / f"{stem}.pdf").write_bytes(b"")
    path = report.write_results_readme(sources, figures, tmp_path / "results" / "README.md", extra="Ran on 2 cores.")
    return path.read_text()


def section(text: str, heading: str) -> str:
    """The markdown from `heading` to the next heading of the same or a higher level."""
    level = heading.split(" ")[0]
    lines = text.splitlines()
    start = lines.index(heading)
    end = next(
        (i for i in range(start + 1, len(lines)) if lines[i].startswith("#") and lines[i].split(" ")[0] <= level),
        len(lines),
    )
    return "\n".join(lines[start:end]).strip()


def table_rows(text: str, first_header: str) -> list[list[str]]:
    """The body rows of the first markdown table whose first header cell is `first_header`."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header} |"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split(" | ")])
    return rows


def verdicts(text: str) -> dict[tuple[str, str], str]:
    return {(row[0], row[1]): row[4] for row in table_rows(text, "quantity")}


# -- the README from the fixtures -----------------------------------------------------------------------------


def test_readme_lists_every_summary_row_in_its_section(readme):
    paper = table_rows(section(readme, "### Settings on the paper's geometry"), "run")
    assert [r[:4] for r in paper] == [["linear", "linear 0.1 m/s", "3", "3/3 = 1.00 [0.44, 1.00]"]]
    assert paper[0][4:] == ["8.03 ± 0.15", "1.0", "none"]
    own = table_rows(section(readme, "## dgrasp's own settings"), "run")
    assert own[0] == ["circular", "spec.yaml not recorded"]  # what differs from the paper's geometry, per run
    assert own[1] == ["linear", "only the speed"]
    body = section(readme, "## dgrasp's own settings")
    assert "| circular | circular 0.1 m/s | 3 | 1/3 = 0.33 [0.06, 0.79] | 9.00 | 6.7 |" in body
    assert "| linear | linear 0.2 m/s | 3 | 2/3 = 0.67 [0.21, 0.94] | 6.20 ± 0.28 | 2.5 | missed: 1 |" in body


def test_readme_verdicts_follow_the_numbers(readme):
    assert verdicts(readme) == {
        ("t_pose mean (s)", "sweep"): "comparable",  # 2.92 measured
        ("t_pose offset, actual − estimate: mean / max (s)", "sweep"): "behind",  # 0.182 > 0.118
        ("IK time per point (s)", "sweep"): "ahead",  # 0.048 wall < 0.094
        ("success", "linear 0.1 m/s"): "comparable",  # 0.96 inside [0.44, 1.00]
        ("grasp time (s)", "linear 0.1 m/s"): "behind",  # 8.03 > 7.2
    }
    behind = section(readme, "## Where dgrasp is behind the paper")
    assert "- grasp time (s), linear 0.1 m/s: 8.03 ± 0.15 (paper: 7.2)" in behind
    assert "linear 0.2" not in behind and "circular" not in behind  # dgrasp's own settings get no verdict


def test_readme_links_only_pngs_scene_first_in_order(tmp_path, readme):
    links = [line.split("](")[1].rstrip(")") for line in readme.splitlines() if line.startswith("![")]
    assert links == ["figures/fig4_tpose.png", "figures/fig5_offset.png", "figures/trial_topdown_linear.png"]
    assert ".pdf)" not in readme and ".gif)" not in readme and "stale_figure" not in readme
    assert "### Top-down view of one trial (linear)" in readme
    figures = tmp_path / "figures"
    figures.mkdir()
    for name in ("fig4_tpose.png", "scene.png", "trial_linear.gif", "fig4_tpose.pdf"):
        (figures / name).write_bytes(b"")
    text = report.figure_section(figures, tmp_path, ["fig4_tpose"])
    assert [line.split("](")[1].rstrip(")") for line in text.splitlines() if line.startswith("![")] == [
        "figures/scene.png",
        "figures/fig4_tpose.png",
    ]
    assert "PDF beside each PNG" in text and "GIF" in text  # said, not linked


def test_readme_is_deterministic(tmp_path, sources, readme):
    again = report.readme_text(sources, tmp_path / "results" / "figures", tmp_path / "results", "Ran on 2 cores.")
    assert again == readme
    assert "Ran on 2 cores." in readme and str(tmp_path) not in readme


def test_failure_reasons_section_is_the_enum(readme):
    body = section(readme, "## Failure reasons")
    assert body.strip().endswith(markdown_list().strip())
    assert all(f"- `{reason}`:" in body for reason in REASONS)
    assert "`out_of_workspace`" in body and "`not_converged`" in body


# -- like for like --------------------------------------------------------------------------------------------


def test_a_run_off_the_paper_geometry_never_gets_a_verdict(tmp_path):
    shutil.copytree(FIXTURES / "linear", tmp_path / "paper")  # named 'paper', but its spec is dgrasp's own
    spec = tmp_path / "paper" / "spec.yaml"
    spec.write_text(spec.read_text().replace("hover: 0.5", "hover: 0.25"))
    sources = catalog.find_sources([tmp_path / "paper"])
    rows = report.comparisons(sources)
    assert [(c.quantity, c.verdict) for c in rows] == [("success", "no data"), ("grasp time (s)", "no data")]
    assert rows[0].measured == "no run on the paper's geometry"
    text = report.readme_text(sources, tmp_path / "figures", tmp_path)
    own = section(text, "## dgrasp's own settings")
    assert "arm.hover=0.25 (paper: 0.5)" in own and "paper (linear) 0.1 m/s" in own
    assert not [v for v in verdicts(text).values() if v in ("ahead", "comparable", "behind")]


def test_the_paper_geometry_is_read_from_the_spec_not_the_folder_name(tmp_path, committed):
    shutil.copytree(RESULTS / "paper", tmp_path / "linear")
    shutil.copytree(RESULTS / "linear", tmp_path / "paper")
    sources = catalog.find_sources([tmp_path])
    compared = {c.setting for c in report.comparisons(sources)}
    # the folder named linear holds the paper's spec, one setting per controller
    assert compared == {f"linear 0.1 m/s, controller.type={c}" for c in CONTROLLERS}
    names = {c.setting.split(" ")[0] for c in report.comparisons(committed) if c.quantity == "success"}
    assert names == {"paper", "fetch-paper", "compute-cost/paper", "full/paper", "full/fetch-paper"}


def test_committed_paper_comparison_is_like_for_like(committed):
    rows = report.comparisons(committed)
    costs = ("0.0005", "0.002", "0.01", "0.094")
    assert {c.setting for c in rows} == {
        "tpose",
        "tpose-fetch",
        *(f"paper (linear) 0.1 m/s, controller.type={c}" for c in CONTROLLERS),
        *(f"fetch-paper (linear) 0.1 m/s, controller.type={c}, robot=fetch" for c in CONTROLLERS),
        # the compute-cost study's 0.3 m/s rows have no paper value to compare with
        *(f"compute-cost/paper (linear) 0.1 m/s, planner.ik_call_s={c}, planner.ik_timeout=2" for c in costs),
        # make reproduce-full's 500-trial runs on the paper's geometry
        *(f"full/paper (linear) 0.1 m/s, controller.type={c}" for c in CONTROLLERS),
        *(f"full/fetch-paper (linear) 0.1 m/s, controller.type={c}, robot=fetch" for c in CONTROLLERS),
    }
    assert all(c.verdict in ("ahead", "comparable", "behind") for c in rows if c.quantity == "success")
    assert all(c.verdict in ("ahead", "comparable", "behind", "no data") for c in rows)  # no data: no grasp to time


def test_a_sweep_off_the_paper_sweep_geometry_gets_no_verdict(tmp_path):
    shutil.copytree(FIXTURES / "sweep", tmp_path / "sweep")
    (tmp_path / "sweep" / "spec.yaml").write_text("name: tpose\narm:\n  pregrasp: [0.6, 0.0]\n  hover: 0.25\n")
    sources = catalog.find_sources([tmp_path / "sweep"])
    assert [c.setting for c in report.comparisons(sources)] == []
    own = section(report.readme_text(sources, tmp_path, tmp_path), "## dgrasp's own settings")
    assert "arm.hover=0.25 (paper: 0.5)" in own and "t_pose mean (s)" in own


# -- labels ---------------------------------------------------------------------------------------------------


def test_the_camera_linear_row_names_every_key_that_differs():
    readme = (RESULTS / "README.md").read_text()
    n = _committed_trials("camera-linear")
    assert re.search(rf"\| camera-linear \| {re.escape(CAMERA_LINEAR_03)} \| {n} \| \d+/{n} = ", readme)
    own = section(readme, "## dgrasp's own settings")
    assert CAMERA_LINEAR_03 in own and CAMERA_LINEAR_03 not in section(readme, "## dgrasp beside the paper")


def test_the_runs_table_says_when_run_json_records_no_command(tmp_path):
    shutil.copytree(RESULTS / "camera-linear", tmp_path / "camera-linear")
    (tmp_path / "camera-linear" / "run.json").unlink()
    text = report.readme_text(catalog.find_sources([tmp_path / "camera-linear"]), tmp_path, tmp_path)
    assert "| camera-linear | — | — | not recorded | panda | not recorded | not recorded | dgrasp's own |" in text
    n = _committed_trials("camera-linear")
    assert f"| camera-linear | camera-linear 0.3 m/s | {n} |" in text  # the grid key alone


# -- trial counts ---------------------------------------------------------------------------------------------


def test_the_summary_says_when_25_trials_cannot_tell_96_from_100(committed):
    summary = catalog.combine(committed, "summary")
    summary = summary.drop(columns=["success_low95", "success_high95"])
    summary["trials"] = summary["successes"] = 25  # every committed setting as if it went 25/25
    note = power_note(summary)
    assert "dgrasp's 25/25 has [0.87, 1.00], which contains the paper's 0.96" in note
    assert "25 trials cannot tell 96 % from 100 %" in note
    assert "only from 93 trials on" in note and "24/25 has the Wilson 95 % interval [0.80, 0.99]" in note


# -- compute cost ---------------------------------------------------------------------------------------------


def test_compute_cost_table_from_the_synthetic_study():
    sources = catalog.find_sources([COMPUTE_COST])
    text = report.readme_text(sources, COMPUTE_COST, COMPUTE_COST)
    rows = table_rows(section(text, "## Compute cost"), "series")
    assert len(rows) == 16
    assert rows[0] == [
        "dgrasp (linear) 0.1 m/s — dgrasp's geometry",
        "0.0005",
        "4",
        "4/4 = 1.00 [0.51, 1.00]",
        "3.15 ± 0.13",
        "none",
    ]
    assert rows[-1][:4] == ["paper (linear) 0.3 m/s — the paper's geometry", "0.094", "4", "1/4 = 0.25 [0.05, 0.70]"]
    assert "brand_new_reason: 1" in rows[7][5]  # an unknown reason is shown as recorded
    compared = {c.setting for c in report.comparisons(sources) if c.quantity == "success"}
    assert compared == {f"paper (linear) 0.1 m/s, planner.ik_call_s={c}" for c in ("0.0005", "0.002", "0.01", "0.094")}
    own = section(text, "## dgrasp's own settings")
    assert "planner.ik_call_s" not in own  # the study has its own section


def test_no_compute_cost_section_without_a_study(committed):
    assert "## Compute cost" in (RESULTS / "README.md").read_text()
    others = [s for s in committed if not s.label.startswith("compute-cost/")]
    assert others and report.compute_cost_section(others) is None


# -- the committed README and the command ---------------------------------------------------------------------


def test_the_committed_results_readme_is_regenerated_byte_for_byte(committed):
    text = report.readme_text(committed, RESULTS / "figures", RESULTS)
    assert text == (RESULTS / "README.md").read_text(), "run `dgrasp report results --out results/README.md`"


def test_the_committed_readme_links_only_committed_pngs():
    lines = (RESULTS / "README.md").read_text().splitlines()
    links = [line.split("](")[1].rstrip(")") for line in lines if "](" in line]
    assert links and all(link.endswith(".png") and (RESULTS / link).is_file() for link in links)
    ignored = (ROOT / ".gitignore").read_text().splitlines()
    assert "*.pdf" in ignored and "results/figures/*.gif" in ignored  # why PDFs and GIFs are never linked


def test_dgrasp_report_writes_the_same_readme(tmp_path, sources):
    out = tmp_path / "site" / "README.md"
    result = CliRunner().invoke(app, ["report", str(FIXTURES), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == str(out)
    assert out.read_text() == report.readme_text(sources, out.parent / "figures", out.parent)


def test_dgrasp_report_on_a_missing_folder_exits_2_with_one_line(tmp_path):
    out = tmp_path / "README.md"
    result = CliRunner().invoke(app, ["report", str(tmp_path / "nowhere"), "--out", str(out)])
    assert result.exit_code == 2 and result.stderr.strip().endswith("nowhere: no such folder")
    assert len(result.stderr.strip().splitlines()) == 1 and not out.exists()


# -- verdicts -------------------------------------------------------------------------------------------------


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
    spec = catalog.read_spec(FIXTURES / "linear")
    rows = {c.quantity: c for c in report.comparisons([catalog.Source(Path("run"), "run", summary=summary, spec=spec)])}
    assert rows["grasp time (s)"].verdict == "ahead" and rows["grasp time (s)"].setting == "run (linear) 0.1 m/s"
    assert rows["success"].verdict == "comparable"  # 0.96 is inside [0.87, 1.00]


@pytest.mark.parametrize(
    ("measured", "expected"), [(7.2, "comparable"), (7.9, "comparable"), (8.0, "behind"), (6.0, "ahead")]
)
def test_time_verdict(measured, expected):
    assert time_verdict(measured, 7.2) == expected


def test_time_verdict_without_data():
    assert time_verdict(math.nan, 7.2) == "no data"


@pytest.mark.parametrize(
    ("successes", "trials", "paper", "expected"),
    [(24, 25, 0.96, "comparable"), (10, 25, 0.96, "behind"), (25, 25, 0.5, "ahead"), (0, 0, 0.96, "no data")],
)
def test_rate_verdict(successes, trials, paper, expected):
    assert rate_verdict(successes, trials, paper) == expected
