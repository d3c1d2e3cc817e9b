"""Every spec shipped in experiments/ passes `dgrasp validate` (its reach check needs the simulator)."""

import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from tests.conftest import EXPERIMENTS

SPECS = sorted(p for p in EXPERIMENTS.glob("*.yaml") if p.name != "studies.yaml")


@pytest.mark.sim
@pytest.mark.parametrize("spec", SPECS, ids=[p.stem for p in SPECS])
def test_every_shipped_spec_validates(spec):
    result = CliRunner().invoke(app, ["validate", str(spec)])
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith(f"# {spec}: valid")


def test_the_shipped_specs_are_found():
    assert {"akinola", "linear", "smoke", "mobile", "static"} <= {p.stem for p in SPECS}
