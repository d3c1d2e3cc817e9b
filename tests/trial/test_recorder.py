"""The trial row's typed records: what controllers and observers report composes into TrialResult, and the
columns of trials.csv change only with a new schema version."""

import dataclasses
import json

from dgrasp.controllers.base import ControllerReport
from dgrasp.trial.observers import ObserverStats
from dgrasp.trial.recorder import TRIALS_SCHEMA, TrialResult
from tests.conftest import ROOT

SCHEMAS = ROOT / "tests" / "fixtures" / "trials_schema.json"


def test_the_columns_are_those_recorded_for_the_schema_version():
    """Dropping, renaming or moving a column fails here until TRIALS_SCHEMA is raised and its list recorded."""
    recorded = json.loads(SCHEMAS.read_text())
    assert str(TRIALS_SCHEMA) in recorded, f"record the columns of schema {TRIALS_SCHEMA} in {SCHEMAS}"
    assert list(TrialResult.columns()) == recorded[str(TRIALS_SCHEMA)]


def test_every_field_of_a_record_is_a_column_with_the_same_default():
    row = {f.name: f for f in dataclasses.fields(TrialResult)}
    for record in (ControllerReport, ObserverStats):
        for f in dataclasses.fields(record):
            assert f.name in row, f"{record.__name__}.{f.name} is not a trials.csv column"
            assert repr(f.default) == repr(row[f.name].default), f.name


def test_the_records_do_not_overlap():
    names = [{f.name for f in dataclasses.fields(r)} for r in (ControllerReport, ObserverStats)]
    assert not names[0] & names[1]


def test_a_misspelt_field_of_a_report_fails_where_it_is_made():
    import pytest

    with pytest.raises(TypeError, match="t_intercpt"):
        ControllerReport(t_intercpt=1.0)
