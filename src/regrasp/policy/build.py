"""A policy by name, from a checkpoint where it needs a model; the on-policy collection's
policy (built in each collection worker)."""

from __future__ import annotations

import numpy as np

from regrasp import fields as F
from regrasp.errors import ConfigError
from regrasp.model.config import resolve_precision
from regrasp.sim.config import SimConfig

POLICIES = ("learned", "cylinder", "random")
SEARCHES = ("random", "cem")


def build_policy(name: str, checkpoint: str | None, objective: str = "max_success",
                 search: str = "random", threshold: float = 0.9,
                 touch_first: bool = False, precision: str = "auto", kappa: float = 1.0,
                 trust_region: float = 0.0, lift_rule: str = "threshold",
                 lift_margin: float = 0.0, stay_near_start: bool = False,
                 unsure_fallback: str = "lift", fallback_after_closes: int = 10):  # fmt: skip
    """``cylinder`` needs no model; ``learned`` and ``random`` read ``checkpoint`` (a training
    folder or checkpoint.pt) and score in ``precision`` (``regrasp.model.config.PRECISIONS``).
    A policy with a model acts in the world its data came from (``policy.sim``, from the
    checkpoint; the default world for older checkpoints). ``kappa``: the pessimistic
    objective's weight on the ensemble members' spread; ``trust_region``: CEM's first spread
    around the current grasp (0: the whole range); ``lift_rule``, ``lift_margin``,
    ``stay_near_start``, ``unsure_fallback``, ``fallback_after_closes``: the learned policy's
    (``LearnedPolicy``)."""
    from regrasp.model.checkpoint import load_checkpoint, model_from_checkpoint, sim_config_of
    from regrasp.plan.search import CEMSearch, RandomSearch
    from regrasp.policy.baselines import CylinderPolicy, RandomRegraspPolicy
    from regrasp.policy.learned import LearnedPolicy

    if name not in POLICIES:
        raise ConfigError("policy", f"must be one of {POLICIES}, got {name!r}")
    if search not in SEARCHES:
        raise ConfigError("search", f"must be one of {SEARCHES}, got {search!r}")
    resolve_precision(precision)  # a bad name is refused before any checkpoint is read
    if name == "cylinder":
        return CylinderPolicy()
    if checkpoint is None:
        raise ConfigError("checkpoint", f"is needed by the {name} policy (a trained model)")
    ckpt = load_checkpoint(checkpoint)
    model = model_from_checkpoint(ckpt)
    sim = sim_config_of(ckpt) or SimConfig()
    if name == "random":
        return RandomRegraspPolicy(stable=_StabilityClassifier(model, precision),
                                   threshold=threshold, sim=sim)  # fmt: skip
    ranges = sim.action_ranges()
    if search == "cem":
        planner = CEMSearch(ranges=ranges, objective=objective, kappa=kappa,
                            trust_region=trust_region)  # fmt: skip
    else:
        planner = RandomSearch(ranges=ranges, objective=objective, threshold=threshold,
                               kappa=kappa)  # fmt: skip
    label = ckpt["variant"] + ("_touch_first" if touch_first else "")
    return LearnedPolicy(model, planner, threshold, name=label, touch_first=touch_first, sim=sim,
                         precision=precision, lift_rule=lift_rule, lift_margin=lift_margin,
                         stay_near_start=stay_near_start, unsure_fallback=unsure_fallback,
                         fallback_after_closes=fallback_after_closes)  # fmt: skip


class _StabilityClassifier:
    """The probability that the current grasp holds: the model with a zero action."""

    def __init__(self, model, precision: str = "auto"):
        from regrasp.plan.actions import action_vectors
        from regrasp.plan.scoring import FastScorer

        self.scorer, self.vectors = FastScorer(model, precision=precision), action_vectors

    def __call__(self, obs: dict) -> float:
        force = float(obs[F.FORCE][0])
        zero = self.vectors(np.array([[0, 0, 0, 0, force]]), np.asarray(obs[F.POSE]), force)
        return float(self.scorer.probabilities(obs, zero)[0])


def checked_learned_policy(checkpoint: str, checkpoint_sha256: str, threshold: float = 0.9,
                           objective: str = "max_success", search: str = "random",
                           kappa: float = 1.0, trust_region: float = 0.0):  # fmt: skip
    """The learned policy of ``checkpoint`` (max_success unless told), checked against the
    hash a run (an on-policy collection, an oracle) was started with; one thread, as each of
    their worker processes has one core. Bound with ``functools.partial``, it is a picklable
    factory."""
    import torch

    from regrasp.model.checkpoint import CheckpointError
    from regrasp.model.checkpoint import checkpoint_sha256 as sha256

    if sha256(checkpoint) != checkpoint_sha256:
        raise CheckpointError(f"{checkpoint} changed since this run started")
    torch.set_num_threads(1)
    return build_policy("learned", checkpoint, objective, search, threshold, kappa=kappa,
                        trust_region=trust_region)  # fmt: skip
