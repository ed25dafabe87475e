"""Search benchmark: how many model evaluations random search and CEM need for the same
decision quality.

    .venv/bin/python benchmarks/bench_search.py --model runs/demo/models/tactile_vision

For held-out contact states of a trained model (its own validation split) and budgets of N
evaluations, each search maximises the predicted success; the quality of a decision is the
gap between its best predicted success and a reference optimum (random search with 50,000
candidates, the best of all runs). Medians over states and seeds.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import regrasp  # noqa: F401  (MUJOCO_GL)
from regrasp.evaluate.analyses import held_out_states
from regrasp.plan.actions import action_vectors
from regrasp.plan.search import CEMSearch, RandomSearch

BUDGETS = (100, 250, 500, 1000, 2000, 5000)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", required=True, help="a `regrasp train` folder")
    parser.add_argument("--states", type=int, default=40)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    _, scorer, states = held_out_states(args.model, max_states=args.states)
    gaps: dict[str, dict[int, list[float]]] = {"random": {}, "cem": {}}
    for item in states:
        encoded = scorer.encode(item)
        pose = item["pose"].numpy().astype(float)
        force = float(item["force_before"])

        def score(c, encoded=encoded, pose=pose, force=force):
            return scorer.probabilities(encoded, action_vectors(c, pose, force))

        runs = {}
        for n in BUDGETS:
            for seed in range(args.seeds):
                rng = np.random.default_rng([seed, n])
                rs = RandomSearch(n_random=n - n // 50, n_force_sweep=n // 50).plan(score, rng)
                cem = CEMSearch(iterations=4, population=n // 4).plan(score, rng)
                runs[n, seed] = (rs.probability, cem.probability)
        ref = (
            RandomSearch(n_random=49000, n_force_sweep=1000)
            .plan(score, np.random.default_rng(99))
            .probability
        )
        best = max([ref, *[p for pair in runs.values() for p in pair]])
        for (n, _), (p_rs, p_cem) in runs.items():
            gaps["random"].setdefault(n, []).append(best - p_rs)
            gaps["cem"].setdefault(n, []).append(best - p_cem)
    table = {m: {n: float(np.median(v)) for n, v in g.items()} for m, g in gaps.items()}
    if args.json:
        print(json.dumps({"states": len(states), "median_gap": table}))
        return
    print(
        f"{len(states)} held-out contact states x {args.seeds} seeds; median gap to the best "
        "predicted success found (lower is better)"
    )
    print("| evaluations | random search | CEM (4 iterations) |")
    print("|---|---|---|")
    for n in BUDGETS:
        print(f"| {n:,} | {table['random'][n]:.4f} | {table['cem'][n]:.4f} |")


if __name__ == "__main__":
    main()
