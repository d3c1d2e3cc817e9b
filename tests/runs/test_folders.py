import json
import os
import stat
import subprocess

import pandas as pd
import pytest

from dgrasp.files import atomic_write_csv, atomic_write_text
from dgrasp.runs import folders as results
from dgrasp.runs.folders import RunFolder, git_state
from dgrasp.spec import ExperimentSpec, load_spec


def test_atomic_write_replaces_the_file(tmp_path):
    path = tmp_path / "a.txt"
    atomic_write_text(path, "old")
    atomic_write_text(path, "new")
    assert path.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_failure_mid_write_leaves_the_old_file_intact(tmp_path, monkeypatch):
    path = tmp_path / "trials.csv"
    atomic_write_text(path, "old contents\n")

    def broken_fsync(fd):
        raise OSError("disk full")

    monkeypatch.setattr(results.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(path, "new contents that never land\n")
    assert path.read_text() == "old contents\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trials.csv"]


def test_csv_uses_unix_line_endings(tmp_path):
    path = tmp_path / "t.csv"
    atomic_write_csv(path, pd.DataFrame({"a": [1, 2], "b": [0.1, 0.25]}))
    data = path.read_bytes()
    assert b"\r" not in data
    assert data == b"a,b\n1,0.1\n2,0.25\n"


def test_run_folder_writes_spec_and_provenance(tmp_path):
    spec = ExperimentSpec(seed=11)
    run = RunFolder(tmp_path / "run", "evaluate", spec, argv=["dgrasp", "evaluate", "x.yaml"]).start()
    info = json.loads((run.path / "run.json").read_text())
    assert info["status"] == "running" and info["seed"] == 11 and info["command"] == "evaluate"
    for key in ("versions", "git", "host", "start", "argv"):
        assert key in info
    assert info["versions"]["python"] and info["versions"]["numpy"]
    assert load_spec(run.path / "spec.yaml") == spec
    run.finish("ok", trials=3)
    info = json.loads((run.path / "run.json").read_text())
    assert info["status"] == "ok" and info["end"] and info["trials"] == 3


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_atomic_writes_get_the_usual_mode_not_mkstemps_0600(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "tpose.csv", "y\n")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "tpose.csv").stat().st_mode) == mode


def test_a_run_that_fails_ends_failed_with_the_reason(tmp_path):
    with pytest.raises(OSError), results.locked_run(tmp_path / "run", ["dgrasp", "evaluate"]):
        RunFolder(tmp_path / "run", "evaluate", ExperimentSpec()).start()
        raise OSError("disk full")
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["status"] == "failed" and info["error"] == "OSError: disk full" and "Traceback" in info["traceback"]
    assert info["end"] and not (tmp_path / "run" / "run.lock").exists()


def test_an_interrupted_run_ends_interrupted(tmp_path):
    with pytest.raises(KeyboardInterrupt), results.locked_run(tmp_path):
        RunFolder(tmp_path, "evaluate", ExperimentSpec()).start()
        raise KeyboardInterrupt
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "interrupted"


def test_a_failure_before_start_leaves_an_earlier_run_json_alone(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({"status": "running", "pid": 1}))
    before = (tmp_path / "run.json").read_text()
    with pytest.raises(ValueError), results.locked_run(tmp_path):
        raise ValueError("bad input found under the lock")
    assert (tmp_path / "run.json").read_text() == before


def _git(root, *args):
    subprocess.run(["git", *args], cwd=root, check=True, capture_output=True)


def test_git_state_is_dirty_for_code_but_not_for_the_results_being_written(tmp_path):
    _git(tmp_path, "init", "-q")
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "summary.csv").write_text("a\n")
    (tmp_path / "spec.yaml").write_text("name: x\n")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x")
    assert git_state(tmp_path)["dirty"] is False
    (tmp_path / "results" / "summary.csv").write_text("b\n")  # a run rewriting committed results
    assert git_state(tmp_path)["dirty"] is False
    (tmp_path / "spec.yaml").write_text("name: y\n")  # an edited spec is a dirty source
    assert git_state(tmp_path) == {"commit": git_state(tmp_path)["commit"], "dirty": True}


def test_the_default_git_state_is_the_whole_checkouts():
    """run.json's commit and dirty flag speak for the checkout (specs, Makefile, tests too), not only dgrasp/."""
    assert (results.PROJECT_ROOT / "pyproject.toml").is_file()
    assert (results.PROJECT_ROOT / "experiments" / "studies.yaml").is_file()


def test_on_a_full_disk_run_json_still_says_how_the_run_ended(tmp_path, monkeypatch):
    """No new file can be made (every atomic write fails with ENOSPC, as on a full disk): run.json is rewritten in
    place, within the blocks it holds, with the status and the counts; a storage failure gets no traceback."""
    import errno

    from dgrasp import files

    run = RunFolder(tmp_path / "run", "evaluate", ExperimentSpec()).start()

    def no_space(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(files.tempfile, "mkstemp", no_space)
    run.finish("failed", finished=12, errored=0, error="storage: trials.jsonl: No space left on device")
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["status"] == "failed" and info["finished"] == 12 and info["error"].startswith("storage: ")
    run.info["status"] = "running"
    run.write_info()
    assert results.settle(tmp_path / "run", "failed", OSError(errno.ENOSPC, "No space left on device", "x.csv"))
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["error"] == "storage: x.csv: No space left on device" and "traceback" not in info
