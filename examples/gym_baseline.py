"""Run a baseline policy through the Gymnasium API and print its success and mean episode length.

    python examples/gym_baseline.py                                   # TrackPolicy, linear belt at 0.3 m/s, 25 episodes
    python examples/gym_baseline.py --spec experiments/circular.yaml --policy random
    python examples/gym_baseline.py --policy scripted                 # the track controller itself (actions ignored)

Needs the `gym` extra (pip install -e ".[gym]"). Episode i uses reset(seed=i): trial i of `dgrasp evaluate`.
"""

from __future__ import annotations

import argparse
import collections
import time

import gymnasium

import dgrasp.gym
from dgrasp.gym.policies import RandomPolicy, TrackPolicy, run_episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default="experiments/linear.yaml")
    parser.add_argument("--speed", type=float, default=0.3)
    parser.add_argument("--episodes", type=int, default=25)
    parser.add_argument("--policy", choices=["track", "random", "scripted"], default="track")
    parser.add_argument("--control-hz", type=float, default=30.0)
    parser.add_argument("--max-sim-s", type=float, default=None, help="the episode's sim-time budget (sim.max_sim_s)")
    args = parser.parse_args()
    overrides = {"path.speed": args.speed, "controller.type": "track"}
    if args.max_sim_s is not None:
        overrides["sim.max_sim_s"] = args.max_sim_s
    scripted = "track" if args.policy == "scripted" else None
    env = gymnasium.make(
        dgrasp.gym.ENV_ID, spec=args.spec, overrides=overrides, control_hz=args.control_hz, controller=scripted
    )
    if args.policy == "random":
        policy = RandomPolicy(env.action_space, seed=0)
    else:
        policy = TrackPolicy(env.unwrapped.experiment, control_hz=args.control_hz)
    start = time.perf_counter()
    episodes = run_episodes(env, policy, range(args.episodes))
    wall = time.perf_counter() - start
    env.close()
    successes = sum(e["success"] for e in episodes)
    steps = sum(e["steps"] for e in episodes)
    reasons = collections.Counter(e["failure_reason"] or "success" for e in episodes)
    print(f"{args.policy} on {args.spec} at {args.speed:g} m/s: {successes}/{len(episodes)} successes")
    print(f"mean episode length {steps / len(episodes):.1f} steps ({steps / len(episodes) / args.control_hz:.2f} s)")
    print(f"outcomes {dict(reasons)}; {steps / wall:.0f} env steps/s over {wall:.1f} s")
    if args.policy != "random":
        for e in episodes:
            if not e["success"]:
                print(f"  seed {e['trial']}: {e['failure_reason']}: {e['result']['detail']}")


if __name__ == "__main__":
    main()
