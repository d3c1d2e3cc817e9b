"""A camera that cannot see the path is refused before any trial; a trial whose object is never observed says so."""

import pytest

from dgrasp.spec import SpecError, load_spec
from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim

BLIND = [
    "observer.type=camera",
    "observer.width=64",
    "observer.height=48",
    "observer.eye=[-0.25,0.7,0.35]",
    "observer.target=[-0.28,1.4,0.35]",  # across the table, away from the belt
]


def test_a_camera_that_never_sees_the_path_is_refused():
    from dgrasp.runs.preflight import check_camera

    spec = load_spec(EXPERIMENTS / "smoke.yaml", BLIND)
    with pytest.raises(SpecError) as err:
        check_camera(spec, "smoke.yaml")
    assert err.value.key == "observer.eye" and "never has the object's path in view" in err.value.message
    check_camera(load_spec(EXPERIMENTS / "smoke.yaml", [*BLIND[:3], "observer.camera=head"]), "head")


def test_a_trial_that_never_sees_the_object_ends_never_seen():
    from dgrasp.trial.run import run_trial

    spec = load_spec(EXPERIMENTS / "smoke.yaml", [*BLIND, "sim.max_sim_s=1.5", "observer.rate_hz=10"])
    result = run_trial(spec, 0)
    assert result.failure_reason == "never_seen" and result.frames > 0 and result.frames_missed == result.frames
    assert f"none of the observer's {result.frames} frames showed the object" in result.detail
