"""Branching benchmark: labelled regrasps per hour, the paper's trial against K branches of a
saved first grasp, side by side in one process.

    .venv/bin/python benchmarks/bench_branching.py [--trials N] [--branches 4 16] [--json]

The paper's trial (``collect.protocol.run_trial``) places an object, fits a cylinder,
approaches, closes, observes and makes one random regrasp: one labelled regrasp. A branched
trial (``run_branched_trial``) does the same first grasp once and then runs K random
regrasps from the exact saved state (``World.reset_to``), each lifted and held: K labelled
regrasps, the placement, the fit, the approach, the first close, its observation and the
release observation shared. The protocols alternate trial by trial on the same world, train
objects and seeds, so the machine's speed affects both alike. Quote the CPU with the figures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.collect.protocol import CollectConfig, run_branched_trial, run_trial
from regrasp.provenance import cpu
from regrasp.sim.objects import load_object_set
from regrasp.sim.world import World


def measure(n_trials: int, branch_counts: list[int]) -> dict:
    world = World(load_object_set("train"))
    cfg = CollectConfig(objects="train", seed=321)
    run_trial(world, 10_000, cfg)  # warm the renderers up
    per_label: dict[str, list[float]] = {"paper": [], **{f"K={k}": [] for k in branch_counts}}
    for t in range(n_trials):
        start = time.perf_counter()
        run_trial(world, t, cfg)
        per_label["paper"].append(time.perf_counter() - start)
        for k in branch_counts:
            start = time.perf_counter()
            run_branched_trial(world, t, cfg, k)
            per_label[f"K={k}"].append((time.perf_counter() - start) / k)
    world.close_renderer()
    paper = statistics.median(per_label["paper"])
    return {
        "cpu": cpu(),
        "trials": n_trials,
        "protocols": {
            name: {
                "median_s_per_labelled_regrasp": statistics.median(v),
                "labelled_regrasps_per_hour": 3600 / statistics.median(v),
                "cheaper_than_paper": paper / statistics.median(v),
            }
            for name, v in per_label.items()
        },
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=12)
    p.add_argument("--branches", type=int, nargs="+", default=[4, 16])
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    r = measure(args.trials, args.branches)
    if args.json:
        print(json.dumps(r))
        return
    print(f"{r['trials']} trials of the train set, one process, {r['cpu']}")
    print("protocol   s per labelled regrasp   labelled regrasps/h   cheaper than the paper's")
    for name, m in r["protocols"].items():
        print(
            f"{name:<10} {m['median_s_per_labelled_regrasp']:>22.3f} "
            f"{m['labelled_regrasps_per_hour']:>21,.0f} {m['cheaper_than_paper']:>24.2f}x"
        )


if __name__ == "__main__":
    main()
