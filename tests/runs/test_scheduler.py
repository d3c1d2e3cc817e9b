"""--scheduler: a peer that accepts TCP but is not a Dask scheduler is refused in seconds, before anything is
written; a real scheduler passes. Every peer is a real process (tests/runs/peers.py)."""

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
