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
