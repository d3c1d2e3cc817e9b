import json

import pandas as pd
import pytest

from dgrasp import results
from dgrasp.results import RunFolder, atomic_write_csv, atomic_write_text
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
