"""The job runner: results in job order, and a failing, crashing or hanging job is a result, not the end."""

import os
import signal
import time

import pytest

from dgrasp import jobs as runner


def square(x):
    return x * x


def boom(x):
    raise ValueError(f"bad {x}")


def die(x):
    os._exit(3)


def hang(x):
    time.sleep(60)


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_back_in_job_order(workers):
    jobs = [runner.Job(str(i), square, (i,)) for i in range(6)]
    results = runner.run_jobs(jobs, workers=workers)
    assert [r.key for r in results] == [str(i) for i in range(6)]
    assert [r.value for r in results] == [i * i for i in range(6)]


@pytest.mark.parametrize("workers", [1, 2])
def test_an_exception_is_recorded_and_the_batch_goes_on(workers):
    jobs = [runner.Job("a", square, (2,)), runner.Job("b", boom, (3,)), runner.Job("c", square, (4,))]
    a, b, c = runner.run_jobs(jobs, workers=workers)
    assert a.value == 4 and c.value == 16
    assert not b.ok and b.error == "ValueError: bad 3"


def test_a_crashed_worker_is_recorded_and_the_batch_goes_on():
    jobs = [runner.Job("a", square, (2,)), runner.Job("b", die, (0,)), runner.Job("c", square, (5,))]
    a, b, c = runner.run_jobs(jobs, workers=2)
    assert a.value == 4 and c.value == 25
    assert b.error.startswith("crash") and "exit code 3" in b.error


def test_a_hanging_job_times_out():
    jobs = [runner.Job("a", hang, (0,)), runner.Job("b", square, (3,))]
    a, b = runner.run_jobs(jobs, workers=2, timeout=1.0)
    assert a.error.startswith("timeout") and b.value == 9


def test_each_failure_has_its_kind():
    jobs = [runner.Job("a", boom, (1,)), runner.Job("b", die, (0,)), runner.Job("c", hang, (0,))]
    a, b, c = runner.run_jobs(jobs, workers=3, timeout=1.0)
    assert (a.kind, b.kind, c.kind) == ("error", "crash", "wall_timeout")
    assert runner.run_jobs([runner.Job("d", square, (2,))])[0].kind == ""


def thread_settings(_):
    return {name: os.environ.get(name) for name in runner.THREAD_VARS}


def test_workers_use_one_thread_each(monkeypatch):
    for name in runner.THREAD_VARS:
        monkeypatch.delenv(name, raising=False)
    results = runner.run_jobs([runner.Job(str(i), thread_settings, (i,)) for i in range(2)], workers=2)
    assert all(r.value == dict.fromkeys(runner.THREAD_VARS, "1") for r in results)


def test_the_default_is_every_core():
    assert runner.default_workers() == len(os.sched_getaffinity(0))


@pytest.mark.parametrize(
    ("tty", "env", "shown"),
    [
        (True, {}, True),
        (False, {}, False),
        (True, {"CI": "true"}, False),
        (True, {"TERM": "dumb"}, False),
        (False, {"DGRASP_PROGRESS": "1"}, True),
        (True, {"DGRASP_PROGRESS": "0"}, False),
    ],
)
def test_progress_shows_on_a_terminal_only(monkeypatch, tty, env, shown):
    for name in ("CI", "TERM", "DGRASP_PROGRESS"):
        monkeypatch.delenv(name, raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    monkeypatch.setattr(runner.sys.stderr, "isatty", lambda: tty, raising=False)
    assert runner.show_progress() is shown


def test_the_bar_counts_successes(monkeypatch, capsys):
    monkeypatch.setenv("DGRASP_PROGRESS", "1")
    with runner.rich_progress("trials", 3) as bar:
        for done, ok in enumerate([True, False, True], 1):
            bar(done, 3)
            bar.record(ok)
    assert (bar.successes, bar.recorded) == (2, 3)
    err = capsys.readouterr().err
    assert "3/3" in err and "2 succeeded" in err


def test_sigterm_becomes_keyboard_interrupt_and_is_restored():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), runner.sigterm_as_interrupt():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
    assert signal.getsignal(signal.SIGTERM) == before


def sweep_point(i):
    return {"iteration": i, "reachable": i != 1}


def test_the_runner_feeds_the_bar_each_result(monkeypatch):
    monkeypatch.setenv("DGRASP_PROGRESS", "0")
    with runner.rich_progress("t_pose sweep", 3) as bar:
        runner.run_jobs([runner.Job(str(i), sweep_point, (i,)) for i in range(3)], workers=1, progress=bar)
    assert (bar.successes, bar.recorded) == (2, 3)
