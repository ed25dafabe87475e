"""Collection benchmark: trials per hour with 1 and 2 workers, where the time goes, bytes.

    .venv/bin/python benchmarks/bench_collect.py [--trials N] [--json]

Collects N trials of the train set into temporary folders with 1 and then 2 local workers.
Reports wall-clock trials/hour (worker start-up included), the steady rate (start-up, i.e. the
time to the first finished shard, excluded), the split of worker time, and bytes per example.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.collect.protocol import CollectConfig
from regrasp.collect.workers import collect
from regrasp.sim.objects import load_object_set

PAPER_TRIALS = 6450


def run(n_trials: int, workers: int, shard_trials: int) -> dict:
    objects = load_object_set("train")
    cfg = CollectConfig(objects="train", seed=123, shard_trials=shard_trials)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        summary = collect(objects, n_trials, Path(tmp) / "d", cfg, workers=workers, progress=False)
        wall = time.perf_counter() - start
    s = summary.seconds
    busy = {k: s.get(k, 0.0) / s["total"] for k in ("physics", "camera", "gelsight", "writing")}
    busy["other"] = 1.0 - sum(busy.values())
    per_trial_worker_s = s["total"] / summary.trials
    steady_per_hour = workers * 3600 / per_trial_worker_s
    return {
        "workers": workers,
        "trials": summary.trials,
        "wall_s": wall,
        "trials_per_hour_wall": summary.trials / wall * 3600,
        "trials_per_hour_steady": steady_per_hour,
        "worker_s_per_trial": per_trial_worker_s,
        "time_split": busy,
        "bytes_per_example": summary.bytes / summary.examples,
        "examples_per_trial": summary.examples / summary.trials,
        "success_rate": summary.successes / summary.trials,
        "paper_scale_minutes": PAPER_TRIALS / steady_per_hour * 60,
        "paper_scale_gb": PAPER_TRIALS
        * summary.examples
        / summary.trials
        * summary.bytes
        / summary.examples
        / 1e9,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=60)
    parser.add_argument("--shard-trials", type=int, default=10)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    results = [run(args.trials, w, args.shard_trials) for w in (1, 2)]
    if args.json:
        print(json.dumps(results, indent=2))
        return
    for r in results:
        split = ", ".join(f"{k} {v:.0%}" for k, v in r["time_split"].items())
        print(
            f"{r['workers']} worker(s): {r['trials']} trials in {r['wall_s']:.0f} s = "
            f"{r['trials_per_hour_wall']:,.0f} trials/h wall, {r['trials_per_hour_steady']:,.0f}"
            f" trials/h steady ({r['worker_s_per_trial']:.2f} worker-s/trial: {split}); "
            f"{r['bytes_per_example'] / 1024:.0f} KiB/example, {r['examples_per_trial']:.2f} "
            f"examples/trial -> the paper's {PAPER_TRIALS} trials: "
            f"{r['paper_scale_minutes']:.0f} min, {r['paper_scale_gb']:.2f} GB"
        )


if __name__ == "__main__":
    main()
