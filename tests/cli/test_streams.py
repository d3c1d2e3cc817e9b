"""A closed or failing stdout never fails a run: real processes with stdout closed (`>&-`), a reader gone (`| true`)
and a full device (`>/dev/full`) finish their run with exit 0 and the same journal as a run printing to a file."""

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import EXPERIMENTS

pytestmark = pytest.mark.sim
SMOKE = str(EXPERIMENTS / "smoke.yaml")


def evaluate(out, workers=1, **popen):
    args = [sys.executable, "-m", "dgrasp", "evaluate", SMOKE, "--trials", "2", "--workers", str(workers)]
    args += ["--out", str(out)]
    return subprocess.Popen(args, stderr=subprocess.PIPE, text=True, **popen)


def rows(out):
    records = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    return [{k: v for k, v in r["row"].items() if "wall" not in k} for r in records]


def test_stdout_closed_gone_or_full_loses_only_what_was_printed(tmp_path):
    with open(tmp_path / "stdout.txt", "w") as fh:
        reference = evaluate(tmp_path / "ref", stdout=fh)
        assert reference.wait(120) == 0
    closed = evaluate(tmp_path / "closed", workers=2, preexec_fn=lambda: os.close(1))  # the pool's workers too
    gone = evaluate(tmp_path / "gone", stdout=subprocess.PIPE)
    gone.stdout.close()  # the reader went away before the first line
    with open("/dev/full", "w") as full:
        filled = evaluate(tmp_path / "full", stdout=full)
    for run, name in ((closed, "closed"), (gone, "gone"), (filled, "full")):
        err = run.communicate(timeout=120)[1]
        assert run.returncode == 0 and "Traceback" not in err and "internal error" not in err, (name, err)
        assert sorted(rows(tmp_path / name), key=lambda r: r["trial"]) == sorted(
            rows(tmp_path / "ref"), key=lambda r: r["trial"]
        )
        if name != "closed":
            assert err.count("stdout failed") == 1, err
    assert "success" in (tmp_path / "stdout.txt").read_text()
