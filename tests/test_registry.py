"""The one registry: every built-in name resolves, its names are the spec's, and methods from outside dgrasp come
in by import path and by entry point."""

from __future__ import annotations

import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest

from dgrasp import registry
from dgrasp.spec import PATH_MODELS, ExperimentSpec, with_overrides
from dgrasp.spec.object_section import ObjectSpec
from dgrasp.spec.profile_section import PROFILE_MODELS

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "patient_controller"


def literal_choices(model, field: str) -> tuple:
    return typing.get_args(model.model_fields[field].annotation)


def test_the_registrys_names_are_the_names_the_spec_accepts():
    from dgrasp.spec.schema import ObserverSpec

    assert tuple(registry.BUILTIN["path"]) == tuple(PATH_MODELS) == tuple(registry.BUILTIN["carrier"])
    assert tuple(registry.BUILTIN["profile"]) == tuple(PROFILE_MODELS)
    assert set(registry.BUILTIN["object"]) == set(literal_choices(ObjectSpec, "shape"))
    assert set(registry.BUILTIN["observer"]) == set(literal_choices(ObserverSpec, "type"))


@pytest.mark.sim
@pytest.mark.parametrize(("kind", "name"), [(k, n) for k, names in registry.BUILTIN.items() for n in names])
def test_every_builtin_name_imports_to_something_callable(kind, name):
    assert callable(registry.load(kind, name))


def test_nothing_is_imported_until_a_name_is_used():
    code = "import sys, dgrasp.registry; print(sorted(m for m in sys.modules if m.startswith('dgrasp.')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['dgrasp.registry']"


def test_an_unknown_name_is_a_spec_error_naming_the_key_and_the_choices():
    with pytest.raises(ValueError, match=r"controller.type: unknown controller 'watch'; allowed: intercept, track"):
        with_overrides(ExperimentSpec(), ["controller.type=watch"])
    with pytest.raises(ValueError, match=r"predictor.detector: unknown detector 'x'; allowed: off, cusum$"):
        with_overrides(ExperimentSpec(), ["predictor.detector=x"])


def test_an_import_path_that_does_not_import_is_a_spec_error():
    with pytest.raises(ValueError, match=r"controller.type: controller 'nope_pkg.ctl:C': cannot import 'nope_pkg.ctl'"):
        with_overrides(ExperimentSpec(), ["controller.type=nope_pkg.ctl:C"])
    with pytest.raises(ValueError, match=r"module 'dgrasp.stats' has no attribute 'Nothing'"):
        with_overrides(ExperimentSpec(), ["controller.type=dgrasp.stats:Nothing"])


def test_a_class_that_is_not_a_controller_is_refused_by_validate(tmp_path):
    from typer.testing import CliRunner

    from dgrasp.cli.app import app

    spec = tmp_path / "s.yaml"
    spec.write_text("name: s\ncontroller:\n  type: dgrasp.stats:wilson_interval\n")
    result = CliRunner().invoke(app, ["validate", str(spec)])
    assert result.exit_code == 2, result.output
    assert result.output.strip().splitlines() == [
        f"{spec}: controller.type: 'dgrasp.stats:wilson_interval' is not a dgrasp.controllers.Controller subclass"
    ]


def test_the_builtin_controllers_are_importable_for_subclassing():
    from dgrasp.controllers import Controller, InterceptController, TrackController

    assert registry.load("controller", "intercept") is InterceptController
    assert registry.load("controller", "track") is TrackController
    assert issubclass(InterceptController, Controller) and issubclass(TrackController, Controller)


def fake_install(site: Path) -> None:
    """What `pip install examples/patient_controller` leaves for importlib.metadata: a dist-info with the entry
    point (the module itself comes from PYTHONPATH)."""
    info = site / "dgrasp_patient-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: dgrasp-patient\nVersion: 0.1.0\n")
    entry_points = (EXAMPLE / "pyproject.toml").read_text().split('[project.entry-points."dgrasp.controllers"]')[1]
    lines = entry_points.split("\n\n")[0].strip().replace('"', "")  # TOML's quoted value, INI's bare one
    (info / "entry_points.txt").write_text(f"[dgrasp.controllers]\n{lines}\n")


RUN_ONE = """
import sys
from dgrasp import registry
from dgrasp.spec import load_spec
from dgrasp.trial.run import run_trial
print(",".join(registry.names("controller")))
for name in sys.argv[1:]:
    r = run_trial(load_spec("experiments/smoke.yaml", [f"controller.type={name}"]), 0)
    print(name, r.success, r.failure_reason or "-", r.t_intercept)
"""


@pytest.mark.sim
def test_the_example_controller_runs_by_its_import_path_and_by_its_entry_point(tmp_path):
    fake_install(tmp_path)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), str(EXAMPLE)])}
    names = ["intercept", "dgrasp_patient:PatientIntercept", "patient"]
    out = subprocess.run(
        [sys.executable, "-c", RUN_ONE, *names], capture_output=True, text=True, env=env, cwd=ROOT, check=True
    ).stdout.splitlines()
    assert out[0] == "intercept,track,patient"
    rows = {line.split()[0]: line.split()[1:] for line in out[1:]}
    assert all(rows[n][0] == "True" for n in names), rows
    assert rows["patient"] == rows["dgrasp_patient:PatientIntercept"]
    plain, patient = float(rows["intercept"][2]), float(rows["patient"][2])
    assert patient > plain  # it started planning at 1 s, later than the plain controller's decision
