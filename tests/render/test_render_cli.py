"""`dgrasp render` of a random_urdf object, as a real process at a tiny size: a graspable one renders; one too wide
for the gripper ends its trial at the set-up (ungraspable), which is said in one line, exit 2, nothing written."""

import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[2]
RANDOM = ["--set", "object.shape=random_urdf", "--set", "object.index=81", "--size", "16x16", "--fps", "2"]


def render(out: Path, *sets: str) -> subprocess.CompletedProcess:
    args = [sys.executable, "-m", "dgrasp", "render", str(EXPERIMENTS / "smoke.yaml"), *RANDOM, *sets]
    return subprocess.run([*args, "--out", str(out)], capture_output=True, text=True, cwd=ROOT, timeout=120)


def test_a_graspable_random_urdf_object_renders(tmp_path):
    out = tmp_path / "random.gif"
    done = render(out, "--set", "object.scale=0.6")  # the objects study's scale
    assert done.returncode == 0, done.stderr
    assert "success" in done.stdout and f"wrote {out}" in done.stdout
    with Image.open(out) as gif:
        assert gif.size == (16, 16) and gif.n_frames >= 4


def test_a_random_urdf_object_too_wide_to_grasp_is_one_line_exit_2_nothing_written(tmp_path):
    out = tmp_path / "random.gif"
    done = render(out)  # at its stored scale object 81 is 9 cm across the narrowest way; the opening is 8 cm
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert lines[0].startswith(f"{EXPERIMENTS / 'smoke.yaml'} (with --set): object: trial 0 ends at its start as "
                               "ungraspable (narrowest top-down width"), lines[0]  # fmt: skip
    assert lines[0].endswith("before its first frame: nothing to render")
    assert "internal error" not in done.stderr and not out.exists() and list(tmp_path.iterdir()) == []
