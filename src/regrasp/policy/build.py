"""A policy by name, from a checkpoint where it needs a model; the on-policy collection's and
the oracle's policy (built in each of their worker processes)."""

from __future__ import annotations

import numpy as np

from regrasp import fields as F
from regrasp.errors import ConfigError
from regrasp.model.config import resolve_precision
from regrasp.policy.config import PolicyConfig
from regrasp.sim.config import SimConfig

POLICIES = ("learned", "cylinder", "random")


def build_policy(
    checkpoint: str | None,
    config: PolicyConfig | None = None,
    name: str = "learned",
    sim: SimConfig | None = None,
):
    """The ``name`` policy (``POLICIES``): ``cylinder`` needs no model; ``learned`` and
    ``random`` read ``checkpoint`` (a training folder or checkpoint.pt) and behave as
    ``config`` says (default: the paper's recipe). A policy acts in ``sim`` when given (a
    real robot's workspace), else in the world its model's data came from (the default world
    for older checkpoints)."""
    from regrasp.model.checkpoint import load_checkpoint
    from regrasp.policy.baselines import CylinderPolicy

    config = config or PolicyConfig()
    if name not in POLICIES:
        raise ConfigError("policy", f"must be one of {POLICIES}, got {name!r}")
    resolve_precision(config.precision)  # refused before any checkpoint is read
    if name == "cylinder":
        return CylinderPolicy(sim=sim or SimConfig())
    if checkpoint is None:
        raise ConfigError("checkpoint", f"is needed by the {name} policy (a trained model)")
    return policy_from_checkpoint(load_checkpoint(checkpoint), config, name, sim)


def policy_from_checkpoint(
    ckpt: dict,
    config: PolicyConfig | None = None,
    name: str = "learned",
    sim: SimConfig | None = None,
):
    """``build_policy`` from a checkpoint already read (``model.checkpoint.load_checkpoint``)."""
    from regrasp.model.checkpoint import model_from_checkpoint, sim_config_of
    from regrasp.model.teacher import TreeTeacher
    from regrasp.policy.baselines import RandomRegraspPolicy
    from regrasp.policy.learned import LearnedPolicy
    from regrasp.policy.teacher import TeacherPolicy

    config = config or PolicyConfig()
    model = model_from_checkpoint(ckpt)
    sim = sim or sim_config_of(ckpt) or SimConfig()
    if isinstance(model, TreeTeacher):
        if name != "learned":
            raise ConfigError("policy", f"{ckpt['path']} is a privileged teacher: use learned")
        return TeacherPolicy(model, config, sim, name=ckpt["variant"])
    if name == "random":
        stable = _StabilityClassifier(model, config.precision)
        return RandomRegraspPolicy(stable=stable, threshold=config.threshold, sim=sim)
    return LearnedPolicy(model, config, sim, name=ckpt["variant"])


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


def checked_learned_policy(checkpoint: str, checkpoint_sha256: str, config: dict):
    """The learned policy of ``checkpoint`` with ``config`` (a ``PolicyConfig.to_dict()``),
    checked against the hash a run (an on-policy collection, an oracle) was started with;
    one thread, as each of their worker processes has one core. Bound with
    ``functools.partial``, it is a picklable factory."""
    import torch

    from regrasp.model.checkpoint import CheckpointError
    from regrasp.model.checkpoint import checkpoint_sha256 as sha256

    if sha256(checkpoint) != checkpoint_sha256:
        raise CheckpointError(f"{checkpoint} changed since this run started")
    torch.set_num_threads(1)
    return build_policy(checkpoint, PolicyConfig.from_dict(config))


def on_policy_factory(on_policy):
    """A picklable factory of the learned policy an on-policy collection's config
    (``collect.protocol.OnPolicyConfig``) names, checked against its recorded hash."""
    from functools import partial

    return partial(
        checked_learned_policy, on_policy.checkpoint, on_policy.checkpoint_sha256, on_policy.policy
    )
