"""The run-folder lock: one holder at a time (across processes), named when refused; released cleanly; a stale lock
of a dead process reported and taken over; the probe writes nothing. The CLI-level case is in test_safety.py."""

import json
import os
import socket
import subprocess
import sys

import pytest

from dgrasp.runs.lock import LOCK_NAME, Holder, LockError, RunLock, check_free, stale_note


def dead_pid() -> int:
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    return int(proc.stdout)


def test_a_second_lock_is_refused_naming_the_holder(tmp_path):
    with RunLock(tmp_path / "run", "dgrasp evaluate a.yaml"):
        with pytest.raises(LockError) as err:
            RunLock(tmp_path / "run", "dgrasp evaluate b.yaml").acquire()
    message = str(err.value)
    assert f"pid {os.getpid()} on {socket.gethostname()}" in message and "dgrasp evaluate a.yaml" in message


HOLD = """
import time
from dgrasp.runs.lock import RunLock
with RunLock({folder!r}, "A"):
    print("held", flush=True)
    time.sleep(30)
"""


def test_another_process_holding_the_lock_is_named(tmp_path):
    folder = tmp_path / "run"
    script = HOLD.format(folder=str(folder))
    holder = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(LockError, match=f"pid {holder.pid} on"):
            RunLock(folder).acquire()
        with pytest.raises(LockError, match=f"pid {holder.pid} on"):
            check_free(folder)
    finally:
        holder.kill()
        holder.wait()
    with RunLock(folder) as lock:  # the kernel dropped the dead holder's lock; its file is stale
        assert lock.stale is not None and lock.stale.pid == holder.pid
        assert "no longer running" in stale_note(lock)


def test_release_removes_the_lock_file_and_a_folder_it_created_if_empty(tmp_path):
    with RunLock(tmp_path / "a" / "b"):
        assert (tmp_path / "a" / "b" / LOCK_NAME).is_file()
    assert not (tmp_path / "a").exists()
    with RunLock(tmp_path / "kept"):
        (tmp_path / "kept" / "trials.csv").write_text("x\n")
    assert sorted(p.name for p in (tmp_path / "kept").iterdir()) == ["trials.csv"]


def test_the_lock_file_names_its_holder(tmp_path):
    with RunLock(tmp_path, "dgrasp evaluate x.yaml --out y"):
        info = json.loads((tmp_path / LOCK_NAME).read_text())
    assert info["pid"] == os.getpid() and info["host"] == socket.gethostname()
    assert info["command"] == "dgrasp evaluate x.yaml --out y" and info["since"]


def test_a_stale_lock_of_a_dead_process_is_reported_and_taken_over(tmp_path):
    pid = dead_pid()
    stale = Holder(pid, socket.gethostname(), "dgrasp evaluate old.yaml", "2026-01-01T00:00:00+00:00")
    (tmp_path / LOCK_NAME).write_text(json.dumps(stale.__dict__))
    with RunLock(tmp_path) as lock:
        assert lock.stale == stale
        text = stale_note(lock)
    assert f"stale lock of pid {pid}" in text and "no longer running" in text and "taken over" in text
    with RunLock(tmp_path) as lock:  # released cleanly: nothing stale the next time
        assert lock.stale is None


def test_the_probe_writes_nothing(tmp_path):
    check_free(tmp_path / "missing")
    check_free(tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_a_folder_that_cannot_be_created_is_bad_input_and_leaves_nothing(tmp_path):
    with pytest.raises(LockError, match="cannot create or lock the run folder"):
        RunLock("/proc/dgrasp-run/a").acquire()
    blocker = tmp_path / "file"
    blocker.write_text("x\n")
    with pytest.raises(LockError, match="cannot create or lock"):
        RunLock(blocker / "run").acquire()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_removing_the_lock_file_under_a_live_run_lets_no_second_run_in(tmp_path):
    """The lock is on the folder, held by the holder's open descriptor: deleting or replacing run.lock fakes nothing."""
    folder = tmp_path / "run"
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD.format(folder=str(folder))], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        (folder / LOCK_NAME).unlink()
        with pytest.raises(LockError, match="in use by another dgrasp run"):
            RunLock(folder).acquire()
        with pytest.raises(LockError, match="in use by another dgrasp run"):
            check_free(folder)
        (folder / LOCK_NAME).write_text(json.dumps(Holder(dead_pid(), socket.gethostname(), "x", "").__dict__))
        with pytest.raises(LockError, match="in use by another dgrasp run"):
            RunLock(folder).acquire()
    finally:
        holder.kill()
        holder.wait()
    with RunLock(folder):
        pass


HOLD_FILE_ONLY = """
import fcntl, json, os, time
fd = os.open({path!r}, os.O_RDWR | os.O_CREAT)
os.write(fd, json.dumps({{"pid": 1, "host": "other-host", "command": "B", "since": "?"}}).encode())
fcntl.flock(fd, fcntl.LOCK_EX)
print("held", flush=True)
time.sleep(30)
"""


def test_a_run_lock_held_where_the_folder_lock_does_not_reach_is_respected(tmp_path):
    """On NFS a folder's flock may hold for one host only; run.lock's flock holds for all. A process holding only
    run.lock (as a run on another host appears) keeps this run out, and its run.lock is left as it was."""
    folder = tmp_path / "run"
    folder.mkdir()
    script = HOLD_FILE_ONLY.format(path=str(folder / LOCK_NAME))
    holder = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        before = (folder / LOCK_NAME).read_bytes()
        with pytest.raises(LockError, match=r"in use by another dgrasp run \(pid 1 on other-host \(B\)"):
            RunLock(folder).acquire()
        assert (folder / LOCK_NAME).read_bytes() == before
    finally:
        holder.kill()
        holder.wait()
