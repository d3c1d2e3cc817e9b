"""The Gymnasium environment's throughput beside `dgrasp evaluate`'s, on the same trials (issue 19: ≥ 0.8×).

Scripted: the tracking controller drives both; the gym episode is the evaluation's trial bit for bit (tests/
test_gym.py), so the ratio of their physics step rates is the wrapper's cost. Action: TrackPolicy through the Box
action, whose every physics step runs the arm's Cartesian velocity layer (dgrasp.sim.servo): its env steps/s is
what a learning loop gets.
"""

from __future__ import annotations

import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINEAR = ROOT / "experiments" / "linear.yaml"


def row(metric: str, value: float, unit: str, note: str = "") -> dict:
    return {"metric": metric, "value": value, "unit": unit, "note": note}


def _gym_episodes(env, policy, seeds) -> tuple[int, int]:
    """(env steps, physics steps) of one episode per seed."""
    from dgrasp.gym.policies import run_episodes

    episodes = run_episodes(env, policy, seeds)
    spec = env.unwrapped.experiment
    physics = sum(round((e["result"]["sim_s"] + spec.path.ramp) * spec.sim.rate_hz) for e in episodes)
    return sum(e["steps"] for e in episodes), physics


def _steps(spec, results) -> int:
    return sum(round((x.sim_s + spec.path.ramp) * spec.sim.rate_hz) for x in results)


def bench_scripted(controller: str, rounds: int, per_round: int) -> list[dict]:
    """`dgrasp evaluate`'s trials and the same trials as scripted gym episodes, in alternating rounds."""
    import gymnasium

    import dgrasp.gym
    from dgrasp.gym.policies import RandomPolicy
    from dgrasp.spec import load_spec
    from dgrasp.trial.run import run_trial

    spec = load_spec(LINEAR, ["path.speed=0.3", f"controller.type={controller}"])
    env = gymnasium.make(dgrasp.gym.ENV_ID, spec=spec, controller=controller)
    ignored = RandomPolicy(env.action_space)
    run_trial(spec, 0)
    _gym_episodes(env, ignored, [0])
    wall = {"evaluate": 0.0, "gym": 0.0}
    steps = {"evaluate": 0, "gym": 0}
    for r in range(rounds):
        seeds = range(1 + r * per_round, 1 + (r + 1) * per_round)
        start = time.perf_counter()
        steps["evaluate"] += _steps(spec, [run_trial(spec, s) for s in seeds])
        wall["evaluate"] += time.perf_counter() - start
        start = time.perf_counter()
        steps["gym"] += _gym_episodes(env, ignored, seeds)[1]
        wall["gym"] += time.perf_counter() - start
    env.close()
    evaluate, gym = steps["evaluate"] / wall["evaluate"], steps["gym"] / wall["gym"]
    n = rounds * per_round
    return [
        row(f"gym: evaluate physics steps/s ({controller}, linear 0.3)", evaluate, "steps/s", f"{n} trials"),
        row(f"gym: scripted episodes physics steps/s ({controller})", gym, "steps/s", "the same trials via gym"),
        row(f"gym: scripted / evaluate ({controller})", gym / evaluate, "x", "issue 19 asks >= 0.8"),
    ]


def bench_policy(episodes: int) -> list[dict]:
    """TrackPolicy through the Box action: env and physics steps per second."""
    import gymnasium

    import dgrasp.gym
    from dgrasp.gym.policies import TrackPolicy
    from dgrasp.spec import load_spec

    spec = load_spec(LINEAR, ["path.speed=0.3"])
    env = gymnasium.make(dgrasp.gym.ENV_ID, spec=spec)
    policy = TrackPolicy(spec)
    _gym_episodes(env, policy, [0])
    start = time.perf_counter()
    env_steps, physics = _gym_episodes(env, policy, range(1, 1 + episodes))
    wall = time.perf_counter() - start
    env.close()
    note = f"{episodes} episodes, 30 Hz control"
    return [
        row("gym: TrackPolicy env steps/s", env_steps / wall, "steps/s", note),
        row("gym: TrackPolicy physics steps/s", physics / wall, "steps/s", "the velocity layer runs every step"),
    ]


def bench_gym(rounds: int = 3, per_round: int = 4) -> list[dict]:
    """Both scripted comparisons and the policy's rates."""
    return [
        *bench_scripted("intercept", rounds, 2 * per_round),
        *bench_scripted("track", rounds, per_round),
        *bench_policy(rounds * per_round),
    ]
