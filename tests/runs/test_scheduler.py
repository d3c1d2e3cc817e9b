"""--scheduler: a peer that accepts TCP but is not a Dask scheduler is refused in seconds, before anything is
written; a real scheduler passes. Every peer is a real process (tests/runs/peers.py)."""

import json
import subprocess
import sys
import time
from contextlib import contextmanager

import pytest
from typer.testing import CliRunner

from dgrasp.cli.app import app
from dgrasp.errors import InputError
from dgrasp.runs import preflight
from tests.cli.test_cli import SMOKE, assert_bad_input
from tests.conftest import ROOT

runner = CliRunner()
REFUSED_WITHIN_S = 6.0


@contextmanager
def peer(mode: str):
    """Start `python -m tests.runs.peers MODE`; yield its address (tcp://127.0.0.1:PORT); kill it."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.runs.peers", mode], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL
    )
    try:
        line = proc.stdout.readline().decode().strip()
        assert line, f"the {mode} peer did not start"
        yield line if "://" in line else f"tcp://127.0.0.1:{line}"
    finally:
        proc.kill()
        proc.wait()


@pytest.mark.parametrize("mode", ["silent", "http", "huge", "garbage"])
def test_a_peer_that_is_not_a_dask_scheduler_is_refused_quickly_and_nothing_is_written(tmp_path, mode):
    out = tmp_path / "out"
    with peer(mode) as address:
        start = time.perf_counter()
        result = runner.invoke(app, ["evaluate", SMOKE, "--out", str(out), "--backend", "dask", "--scheduler", address])
        took = time.perf_counter() - start
    assert_bad_input(result, f"--scheduler {address}", "is not a Dask scheduler")
    assert took < REFUSED_WITHIN_S, f"{mode}: refused after {took:.1f} s"
    assert not out.exists()


def test_a_real_scheduler_passes_and_one_without_workers_is_noted(capsys):
    with peer("scheduler") as address:
        start = time.perf_counter()
        preflight.check_scheduler("dask", address)
        took = time.perf_counter() - start
    assert took < REFUSED_WITHIN_S
    assert "has no workers yet" in capsys.readouterr().err


def test_a_dask_server_that_is_not_the_scheduler_is_refused():
    """A worker answers Dask's handshake, but is not what --scheduler names."""
    with peer("scheduler") as address:
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            worker_address = _worker_address(worker)
            with pytest.raises(InputError, match=r"--scheduler tcp://127\.0\.0\.1:\d+: .* (is|not) a Dask"):
                preflight.check_scheduler("dask", worker_address)
        finally:
            worker.kill()
            worker.wait()


def _worker_address(worker: subprocess.Popen) -> str:
    """The address a `dask worker` logs as it starts (its stderr: `Start worker at: tcp://...`)."""
    for line in worker.stderr:
        if "Start worker at:" in line:
            return line.split("Start worker at:")[1].strip()
    raise AssertionError("the worker did not start")


@pytest.mark.sim
def test_a_scheduler_lost_mid_run_ends_it_failed_and_resume_runs_the_rest(tmp_path):
    """The scheduler dies while trials run: the trials it owed are no results (never journalled as errors), the
    run ends failed with one line and the resume command, and --resume on a new scheduler runs exactly the rest."""
    out, trials = tmp_path / "run", 12
    with peer("scheduler") as address:
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1", "--nthreads", "1"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            args = [sys.executable, "-m", "dgrasp", "evaluate", SMOKE, "--trials", str(trials), "--out", str(out)]
            run = subprocess.Popen(
                [*args, "--backend", "dask", "--scheduler", address], stderr=subprocess.PIPE, text=True
            )
            journal = out / "trials.jsonl"
            deadline = time.time() + 120
            while time.time() < deadline and (not journal.exists() or journal.read_bytes().count(b"\n") < 2):
                time.sleep(0.05)
        finally:
            worker.kill()
            worker.wait()
    _, err = run.communicate(timeout=120)  # the scheduler was killed on leaving the block
    lines = err.strip().splitlines()
    assert run.returncode == 1 and "Traceback" not in err, err
    assert "lost the Dask scheduler" in lines[-1] and lines[-1].endswith(" --resume"), err
    records = [json.loads(x) for x in journal.read_text().splitlines()]
    assert 2 <= len(records) < trials and not any(r["row"]["failure_reason"] == "error" for r in records)
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and info["error"].startswith("backend: ") and info["finished"] == len(records)
    resumed = subprocess.run([*args, "--workers", "2", "--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert sorted(json.loads(x)["trial"] for x in journal.read_text().splitlines()) == list(range(trials))
