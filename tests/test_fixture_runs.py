"""Refactors keep results: the first trials of the fixed set (tests/fixture_runs.py) give the rows recorded before
the code moved, identical but for the wall-clock columns on the platform they were recorded on (elsewhere: the same
outcomes, measured values within fixture_runs.TOLERANCE). `python -m tests.fixture_runs` compares all 10 of each."""

import io

import pandas as pd
import pytest

from tests import fixture_runs

pytestmark = pytest.mark.sim
FIRST = 2  # trials per setting checked in `make test` (1 for the camera's, which render)


def _read(text_or_path) -> pd.DataFrame:
    return pd.read_csv(text_or_path, keep_default_na=False, na_values=[""])


@pytest.mark.parametrize("name", list(fixture_runs.SETTINGS))
def test_trial_rows_are_unchanged(name):
    from dgrasp.trial.run import run_trial

    spec = fixture_runs.spec_of(name)
    first = 1 if spec.observer.type == "camera" else FIRST
    expected = _read(fixture_runs.FIXTURES / f"{name}.csv").head(first)
    actual = pd.DataFrame([run_trial(spec, i).row() for i in range(first)])
    actual = _read(io.StringIO(actual.to_csv(index=False)))
    assert fixture_runs.differences(expected, actual, exact=fixture_runs.recorded_here()) == []


def test_sweep_rows_are_unchanged():
    expected = _read(fixture_runs.FIXTURES / "tpose.csv")
    actual = _read(io.StringIO(fixture_runs.run_sweep_fixture().to_csv(index=False)))
    assert fixture_runs.differences(expected, actual, exact=fixture_runs.recorded_here()) == []


def test_off_the_recording_platform_outcomes_stay_exact_and_values_close():
    row = pd.DataFrame([{"success": True, "failure_reason": "", "plans": 2, "pred_error": 0.004, "t_intercept": 2.5}])
    values = row.assign(pred_error=0.0041, t_intercept=2.5000001)
    assert fixture_runs.differences(row, values, exact=False) == []
    assert len(fixture_runs.differences(row, values, exact=True)) == 2
    assert fixture_runs.differences(row.assign(yaw_error=1.0), row.assign(yaw_error=1.7), exact=False) == []
    for changed in ({"success": False}, {"failure_reason": "dropped"}, {"plans": 3}, {"pred_error": 0.0055}):
        assert fixture_runs.differences(row, row.assign(**changed), exact=False) != [], changed
