"""A policy by name, from a checkpoint where it needs a model (the command line's --policy)."""

from __future__ import annotations

import numpy as np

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
