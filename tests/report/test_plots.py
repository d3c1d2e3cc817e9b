import shutil
from functools import partial
from pathlib import Path

import pytest
from matplotlib.collections import PolyCollection
from matplotlib.container import BarContainer, ErrorbarContainer
from matplotlib.figure import Figure

from dgrasp.failures import REASONS
from dgrasp.report import catalog, plots
from dgrasp.report.figures.draw import reason_colour, reason_order

FIXTURES = Path(__file__).parents[1] / "fixtures" / "plots"
COMPUTE_COST = Path(__file__).parents[1] / "fixtures" / "compute-cost"
PACKAGE = Path(plots.__file__).parent
EXPECTED_STEMS = [
    "fig4_tpose",
    "fig5_offset",
    "fig6_ik_time",
    "fig7_grasp_time",
    "pred_error_vs_horizon",
    "success_vs_speed",
    "failure_reasons",
    "trial_topdown_linear",
]
SIMULATOR = ("pybullet", "dgrasp.sim", "dgrasp.trial.run")
MAX_LINES = 400


@pytest.fixture(scope="module")
def sources():
    return plots.find_sources([FIXTURES])


@pytest.fixture(scope="module")
def tpose():
    return plots.read_table(FIXTURES / "sweep" / "tpose.csv", "tpose")


@pytest.fixture(scope="module")
def cost_sources():
    return catalog.find_sources([COMPUTE_COST])


def data_lines(ax):
    return [line for line in ax.lines if not (line.get_gid() or "").startswith("paper:")]


def paper_line(ax, key):
    (line,) = [line for line in ax.lines if line.get_gid() == f"paper:{key}"]
    return line


def legend_texts(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


# -- sources --------------------------------------------------------------------------------------------------


def test_find_sources_labels_each_results_folder(sources):
    by_label = {s.label: s for s in sources}
    assert list(by_label) == ["circular", "linear", "sweep"]
    assert by_label["sweep"].tpose is not None and by_label["sweep"].trials is None
    assert by_label["sweep"].name == "tpose" and by_label["sweep"].display == "sweep"
    assert by_label["linear"].display == "linear"
    assert by_label["linear"].examples["feasible"].dtype == bool
    assert by_label["linear"].trials["success"].tolist() == [True, True, True, True, False, True]
    assert by_label["linear"].run.base_spec == "paper.yaml" and by_label["linear"].spec["arm"]["hover"] == 0.5


def test_find_sources_searches_subfolders(tmp_path):
    shutil.copytree(FIXTURES / "linear", tmp_path / "results" / "linear" / "evaluate")
    (found,) = plots.find_sources([tmp_path / "results"])
    assert found.label == "linear/evaluate" and found.slug == "linear_evaluate"


def test_find_sources_names_an_empty_folder(tmp_path):
    empty = tmp_path / "empty"
    (empty / "sub").mkdir(parents=True)
    (empty / "spec.yaml").write_text("name: nothing\n")
    with pytest.raises(plots.NoResultsError, match="empty: no results"):
        plots.find_sources([empty])


def test_find_sources_names_a_missing_folder(tmp_path):
    with pytest.raises(plots.NoResultsError, match="nowhere: no such folder"):
        plots.find_sources([tmp_path / "nowhere"])


def test_find_sources_rejects_a_csv_without_its_columns(tmp_path):
    (tmp_path / "trials.csv").write_text("a,b\n1,2\n")
    with pytest.raises(plots.NoResultsError, match="missing columns"):
        plots.find_sources([tmp_path])


def test_extra_columns_are_kept_and_ignored(cost_sources):
    trials = catalog.combine(cost_sources, "trials")
    assert {"ik_solves", "compute_wall_s"} <= set(trials.columns)
    assert catalog.grid_keys(cost_sources[0].trials) == ["planner.ik_call_s", "path.speed"]


def test_fig4_tpose(tpose):
    fig = plots.plot_tpose(tpose, "sweep")
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    ax, twin = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel(), twin.get_ylabel()) == ("iteration", "t_pose (s)", "y (m)")
    assert ax.get_title().startswith("Fig. 4") and "sweep" in ax.get_title()
    assert len(data_lines(ax)) == 2 and len(twin.lines) == 1
    assert paper_line(ax, "t_pose_mean").get_ydata()[0] == pytest.approx(2.92)
    assert len(legend_texts(ax)) == 4


def test_fig5_offset(tpose):
    fig = plots.plot_offset(tpose)
    (ax,) = fig.axes
    assert ax.get_ylabel() == "offset: actual − estimate (s)" and ax.get_title().startswith("Fig. 5")
    assert len(data_lines(ax)) == 1
    assert paper_line(ax, "offset_mean").get_ydata()[0] == pytest.approx(0.118)


def test_fig6_ik_time(tpose):
    fig = plots.plot_ik_time(tpose)
    (ax,) = fig.axes
    assert ax.get_ylabel() == "IK time per point (s)" and ax.get_title().startswith("Fig. 6")
    assert [line.get_label().split(" (")[0] for line in data_lines(ax)] == ["sim, charged", "wall, measured"]
    assert paper_line(ax, "ik_time").get_ydata()[0] == pytest.approx(0.094)


def test_fig7_grasp_time_one_series_per_setting(sources):
    trials = plots.combine(sources, "trials")
    fig = plots.plot_grasp_time(trials[trials["path"] == "linear"])
    (ax,) = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("trial", "grasp time (s)")
    assert ax.get_title().startswith("Fig. 7")
    assert [line.get_label().split(" (")[0] for line in data_lines(ax)] == ["linear 0.1 m/s", "linear 0.2 m/s"]
    assert paper_line(ax, "grasp_time").get_ydata()[0] == pytest.approx(7.2)
    assert paper_line(ax, "peer_grasp_time").get_ydata()[0] == pytest.approx(8.3)
    assert len(ax.collections) == 1  # the one failed trial, marked at 0 s


def test_fig7_uses_the_paper_geometry_when_present(sources):
    chosen, note = plots._fig7_trials(plots.combine(sources, "trials"))
    assert set(chosen["setting"]) == {"linear 0.1 m/s"} and note.startswith("the paper's geometry")


def test_fig7_leaves_out_linear_runs_on_dgrasps_own_geometry(tmp_path):
    shutil.copytree(FIXTURES / "linear", tmp_path / "own")
    spec = tmp_path / "own" / "spec.yaml"
    spec.write_text(spec.read_text().replace("hover: 0.5", "hover: 0.25"))
    chosen, note = plots._fig7_trials(plots.combine(plots.find_sources([tmp_path / "own"]), "trials"))
    assert note == "all settings" and set(chosen["setting"]) == {"own (linear) 0.1 m/s", "own (linear) 0.2 m/s"}


# -- ours -----------------------------------------------------------------------------------------------------


def test_success_vs_speed_per_path_with_intervals_and_references(sources):
    fig = plots.plot_success_vs_speed(plots.combine(sources, "summary"))
    (ax,) = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("object speed (m/s)", "success rate")
    assert "Wilson" in ax.get_title()
    bars = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    # only speed sweeps are drawn: the circular fixture has a single speed (it stays in the README table)
    assert [c.get_label() for c in bars] == ["linear (n=3)", "Akinola et al.: 0.87–0.93 at 0.05 m/s"]
    star = paper_line(ax, "success")
    assert (star.get_xdata()[0], star.get_ydata()[0]) == (pytest.approx(0.1), pytest.approx(0.96))


def test_pred_error_vs_horizon_mean_and_band(sources):
    trials = plots.combine(sources, "trials")
    fig = plots.plot_pred_error_vs_horizon(trials)
    (ax,) = fig.axes
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("prediction horizon (s)", "prediction error (mm)")
    assert len(ax.lines) == 3 and len([c for c in ax.collections if isinstance(c, PolyCollection)]) == 3
    circular = ax.lines[0]
    assert list(circular.get_xdata()) == [0.25, 0.5, 1.0, 2.0, 3.0]
    assert circular.get_ydata()[0] == pytest.approx((4 + 6 + 10) / 3)  # mm
    pooled = plots.plot_pred_error_vs_horizon(trials, by="family").axes[0]
    assert [line.get_label() for line in pooled.lines] == ["circular (n=3)", "linear (n=6)"]


def test_failure_reasons_stacked_counts(sources):
    summary = plots.combine(sources, "summary")
    counts = plots.failure_counts(summary)
    assert list(counts.columns) == ["no_feasible_intercept", "missed"]
    assert counts.to_dict("list") == {"no_feasible_intercept": [1, 0, 0], "missed": [1, 0, 1]}
    (ax,) = plots.plot_failure_reasons(summary).axes
    assert ax.get_xlabel() == "failed trials (count)" and ax.get_title() == "Failure reasons per setting"
    assert len([c for c in ax.containers if isinstance(c, BarContainer)]) == 2
    assert [t.get_text() for t in ax.get_yticklabels()] == ["circular 0.1 m/s", "linear 0.1 m/s", "linear 0.2 m/s"]
    assert [t.get_text().strip() for t in ax.texts] == ["2/3", "0/3", "1/3"]
    assert ax.yaxis_inverted()  # the first setting on top


def test_failure_reasons_follow_the_enum_and_keep_unknown_ones(cost_sources):
    counts = plots.failure_counts(catalog.combine(cost_sources, "summary"))
    assert list(counts.columns) == ["not_converged", "ik_timeout", "missed", "brand_new_reason"]
    assert reason_order(["zz", "out_of_workspace", "not_converged"]) == ["not_converged", "out_of_workspace", "zz"]
    assert len({reason_colour(r) for r in REASONS}) == len(REASONS)  # one colour per known reason


def test_trial_topdown_marks_every_kind(sources):
    examples = next(s for s in sources if s.label == "linear").examples
    (ax,) = plots.plot_trial_topdown(examples, label="linear").axes
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x (m), away from the robot" and ax.get_ylabel() == "y (m), across"
    assert [line.get_label() for line in ax.lines] == ["true path", "prediction at decision"]
    assert [c.get_label() for c in ax.collections] == [
        "observations (5)",
        "feasible candidates (2)",
        "infeasible candidates (1)",
        "chosen intercept",
        "object at grasp",
        "gripper at grasp",
        "robot base",
    ]
    assert [t.get_text() for t in ax.texts] == ["robot"]


def test_compute_cost_figure_one_line_per_speed_and_geometry(cost_sources):
    table = catalog.compute_cost_table(cost_sources)
    rate_ax, time_ax = plots.plot_compute_cost(table).axes
    assert rate_ax.get_xscale() == "log" and time_ax.get_xscale() == "log"
    assert rate_ax.get_ylabel() == "success rate" and time_ax.get_ylabel().startswith("grasp time (s)")
    bars = [c for c in rate_ax.containers if isinstance(c, ErrorbarContainer)]
    assert [c.get_label() for c in bars] == [
        "dgrasp (linear) 0.1 m/s — dgrasp's geometry (n=4)",
        "dgrasp (linear) 0.3 m/s — dgrasp's geometry (n=4)",
        "paper (linear) 0.1 m/s — the paper's geometry (n=4)",
        "paper (linear) 0.3 m/s — the paper's geometry (n=4)",
    ]
    line = bars[2].lines[0]
    assert list(line.get_xdata()) == [0.0005, 0.002, 0.01, 0.094]
    assert list(line.get_ydata()) == [1.0, 1.0, 0.75, 0.5]  # paper geometry, 0.1 m/s: 4, 4, 3, 2 of 4
    low, _ = catalog.wilson_interval(3, 4)
    segments = bars[2].lines[2][0].get_segments()
    assert segments[2][0][1] == pytest.approx(low)  # the Wilson interval of 3/4 at 0.01 s
    assert [ln.get_xdata()[0] for ln in rate_ax.lines if ln.get_gid() == "paper:ik_time"] == [0.094]
    assert len([c for c in time_ax.containers if isinstance(c, ErrorbarContainer)]) == 4


def test_compute_cost_is_found_by_its_grid_not_its_name(tmp_path, cost_sources):
    shutil.copytree(COMPUTE_COST / "paper", tmp_path / "anything")
    (found,) = catalog.find_sources([tmp_path / "anything"])
    assert catalog.is_compute_cost(found)
    assert not any(catalog.is_compute_cost(s) for s in plots.find_sources([FIXTURES]))
    assert "compute_cost" in plots.figure_stems([found])


# -- plot_all and saving --------------------------------------------------------------------------------------


def test_figure_plan_names(sources):
    assert plots.figure_stems(sources) == EXPECTED_STEMS


def test_figure_plan_keeps_compute_cost_studies_out_of_the_general_figures(sources, cost_sources):
    stems = plots.figure_stems([*sources, *cost_sources])
    assert stems == [*EXPECTED_STEMS[:-1], "compute_cost", EXPECTED_STEMS[-1]]
    success = dict(plots.figure_plan([*sources, *cost_sources]))["success_vs_speed"]
    summary = success.args[0]
    assert set(summary["source"]) == {"circular", "linear"}


def test_figure_plan_labels_several_sweeps(tmp_path):
    shutil.copytree(FIXTURES / "sweep", tmp_path / "sweep")
    both = plots.find_sources([FIXTURES / "sweep", tmp_path / "sweep"])
    stems = plots.figure_stems(both)
    assert stems == [
        f"fig{n}_{k}_{s}" for s in ("sweep", "sweep-2") for n, k in ((4, "tpose"), (5, "offset"), (6, "ik_time"))
    ]


def test_plot_all_writes_byte_identical_files_on_rerun(tmp_path):
    (tmp_path / "run").mkdir()  # a summary alone: the two cheapest figures keep the suite fast
    shutil.copy(FIXTURES / "circular" / "summary.csv", tmp_path / "run" / "summary.csv")
    run = plots.find_sources([tmp_path / "run"])
    first = plots.plot_all(run, tmp_path / "a")
    expected = [
        tmp_path / "a" / f"{stem}.{ext}" for stem in ("success_vs_speed", "failure_reasons") for ext in ("png", "pdf")
    ]
    assert first == expected and sorted((tmp_path / "a").iterdir()) == sorted(expected)
    copies = [p.read_bytes() for p in first]
    plots.plot_all(run, tmp_path / "b")
    for path, data in zip(expected, copies, strict=True):
        assert (tmp_path / "b" / path.name).read_bytes() == data, path.name
    png, pdf = copies[0], copies[1]
    assert png.startswith(b"\x89PNG") and b"Software" not in png
    assert pdf.startswith(b"%PDF") and b"CreationDate" not in pdf and b"Producer" not in pdf


def test_plot_all_on_several_processes_writes_what_one_writes_in_order(tmp_path, monkeypatch):
    def figure(text):
        fig = Figure(figsize=(1, 1))
        fig.text(0.5, 0.5, text)
        return fig

    plan = [(f"f{i}", partial(figure, str(i))) for i in range(5)]
    monkeypatch.setattr(plots, "figure_plan", lambda sources: plan)
    one = plots.plot_all([], tmp_path / "a")
    for workers in (2, 3):
        many = plots.plot_all([], tmp_path / f"w{workers}", workers=workers)
        assert (
            [p.name for p in many] == [p.name for p in one] == [f"f{i}.{e}" for i in range(5) for e in ("png", "pdf")]
        )
        for a, b in zip(one, many, strict=True):
            assert a.read_bytes() == b.read_bytes(), (workers, a.name)
