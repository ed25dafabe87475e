"""Evaluation benchmark: grasp trials per hour for the cylinder baseline and a learned policy.

    .venv/bin/python benchmarks/bench_evaluate.py --checkpoint runs/crossval/tactile_vision/fold0

Runs N episodes of the easy set per policy in one process (the learned policy scores 5,000
candidates per decision); without --checkpoint only the cylinder baseline runs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.evaluate.episode import run_episode
from regrasp.policy.build import build_policy
from regrasp.sim.objects import load_object_set
from regrasp.sim.world import World


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--checkpoint", default=None)
    parser.add_argument("--episodes", type=int, default=11)
    args = parser.parse_args()
    objects = load_object_set("easy")
    world = World(objects)
    names = ["cylinder"] + (["learned"] if args.checkpoint else [])
    for name in names:
        policy = build_policy(name, args.checkpoint, "max_success", "random", 0.9)
        rng = np.random.default_rng(0)
        start = time.perf_counter()
        eps = [
            run_episode(world, policy, objects.names()[i % len(objects)], rng)
            for i in range(args.episodes)
        ]
        wall = time.perf_counter() - start
        regrasps = np.mean([e.regrasps for e in eps])
        rate = args.episodes / wall * 3600
        print(
            f"{policy.name}: {args.episodes} episodes in {wall:.0f} s = {rate:,.0f} trials/h "
            f"({regrasps:.1f} regrasps each)"
        )


if __name__ == "__main__":
    main()
