"""`regrasp evaluate`: N trials per object for one policy; Table 2 and metrics.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from regrasp import fileio
from regrasp.evaluate.episode import run_episode
from regrasp.evaluate.table2 import aggregate, markdown, to_csv
from regrasp.sim.objects import ObjectSet
from regrasp.sim.world import World

POLICIES = ("learned", "cylinder", "random")


def build_policy(name: str, checkpoint: str | None, objective: str, search: str,
                 threshold: float, touch_first: bool = False):  # fmt: skip
    from regrasp.plan.search import CEMSearch, RandomSearch
    from regrasp.policy.baselines import CylinderPolicy, RandomRegraspPolicy

    if name == "cylinder":
        return CylinderPolicy()
    if name not in POLICIES:
        raise ValueError(f"--policy must be one of {POLICIES}, got {name!r}")
    if checkpoint is None:
        raise ValueError(f"--policy {name} needs --checkpoint (a trained model)")
    from regrasp.train.checkpoint import load_checkpoint, model_from_checkpoint

    ckpt = load_checkpoint(checkpoint)
    model = model_from_checkpoint(ckpt)
    if name == "random":
        from regrasp.plan.actions import action_vectors
        from regrasp.plan.scoring import FastScorer

        scorer = FastScorer(model)

        def stable(obs) -> float:  # the current grasp, unchanged: a zero action
            zero = np.array([[0, 0, 0, 0, float(obs["force"][0])]])
            vec = action_vectors(zero, np.asarray(obs["pose"]), float(obs["force"][0]))
            return float(scorer.probabilities(obs, vec)[0])

        return RandomRegraspPolicy(stable=stable, threshold=threshold)
    from regrasp.policy.learned import LearnedPolicy

    planner = (CEMSearch() if search == "cem"
               else RandomSearch(objective=objective, threshold=threshold))  # fmt: skip
    if search not in ("random", "cem"):
        raise ValueError(f"--search must be random or cem, got {search!r}")
    label = ckpt["variant"] + ("_touch_first" if touch_first else "")
    return LearnedPolicy(model, planner, threshold, name=label, touch_first=touch_first)


def evaluate(objects: ObjectSet, set_name: str, policy, out: Path, trials: int, seed: int,
             max_regrasps: int, progress: bool = True) -> dict:  # fmt: skip
    from tqdm import tqdm

    if trials < 1:
        raise ValueError(f"--trials must be at least 1, got {trials}")
    world = World(objects)
    episodes = []
    total = trials * len(objects)
    with tqdm(total=total, disable=not progress, desc=policy.name, unit="grasp") as bar:
        for i, name in enumerate(objects.names()):
            for t in range(trials):
                rng = np.random.default_rng([seed, i, t])
                episodes.append(run_episode(world, policy, name, rng, max_regrasps))
                bar.update(1)
    world.close_renderer()
    result = aggregate(episodes)
    out.mkdir(parents=True, exist_ok=True)
    results = {policy.name: result}
    fileio.write_text(out / "table2.md", markdown(results, set_name))
    fileio.write_text(out / "table2.csv", to_csv(results))
    fileio.write_text(out / "episodes.jsonl",
                      "".join(json.dumps(e.to_dict()) + "\n" for e in episodes))  # fmt: skip
    fileio.write_text(out / "metrics.json", json.dumps(result, indent=2))  # written last
    return result
