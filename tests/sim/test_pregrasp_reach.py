"""An arm.pregrasp out of reach is refused before anything runs, and the t_pose sweep of one is a table of
unreachable rows, never an internal error."""

import pytest

from dgrasp.spec import validate_spec
from dgrasp.tpose import sweep

pytestmark = pytest.mark.sim

FAR = {"name": "far", "arm": {"pregrasp": [0.97, -0.72], "hover": 0.62}}


def test_the_reach_check_names_an_unreachable_pregrasp():
    from dgrasp.sim.reach import path_reach, pregrasp_problem

    spec = validate_spec(FAR, "far.yaml")
    assert "out of the panda's reach" in pregrasp_problem(spec)
    ok, why = path_reach(spec)
    assert not ok and why.startswith("arm.pregrasp: ")
    assert pregrasp_problem(validate_spec({"arm": {"pregrasp": [0.55, 0.12]}}, "near")) == ""


def test_the_sweep_of_an_unreachable_pregrasp_is_rows_not_an_error():
    frame = sweep.run_sweep(validate_spec(FAR, "far.yaml"), [0.13, -0.07], workers=1)
    assert list(frame["y"]) == [0.13, -0.07] and not frame["reachable"].any()
    assert frame["reason"].str.contains("pre-grasp").all() and frame["t_pose_actual"].isna().all()
    assert "0 reachable" in sweep.summary_text(frame)


def test_a_failed_sweep_point_is_named_not_a_pandas_shape_error(monkeypatch):
    def broken(spec, iteration, y):
        raise ValueError("a solver's bug")

    monkeypatch.setattr(sweep, "_sweep_job", broken)
    with pytest.raises(RuntimeError, match=r"t_pose sweep: 2 of 2 points failed \(y = \+0\.130: ValueError"):
        sweep.run_sweep(validate_spec({"name": "x"}, "x"), [0.13, -0.07], workers=1)
