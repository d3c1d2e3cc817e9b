"""The job runner: results in job order, and a failing, crashing or hanging job is a result, not the end."""

import os
import time

import pytest

from dgrasp import runner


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
