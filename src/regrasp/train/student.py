"""A student: the paper's network taught by the privileged teacher as well as by its labels.

The planner asks f(s, a) about thousands of actions of one state; the data label at most K
of them. The teacher (``model.teacher``) scores any action of any stored state from the
simulator's state, without simulating it. So each training step draws, for every state of
the batch, ``teacher_actions`` actions as the planner draws its candidates (uniform in the
paper's ranges, a zero-motion force change with the planner's share, each cut to the
workspace from the state's pose as the robot would run it), and adds the cross-entropy of
the network's score of each against the teacher's probability, weighted
``teacher_weight``. The state is encoded once; its actions cost the action branch and the
head only. Targets are computed as training needs them: nothing is stored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as nnf

from regrasp import fields as F
from regrasp.data.dataset import GraspDataset, action_vectors
from regrasp.model.checkpoint import load_checkpoint, model_from_checkpoint
from regrasp.model.teacher import VARIANT, TreeTeacher, teacher_features
from regrasp.sim.config import PAPER_FORCE_SWEEP, PAPER_RANDOM_CANDIDATES, SimConfig
from regrasp.sim.privileged import object_properties
from regrasp.train.teacher import data_objects

# The planner's share of zero-motion force changes among its candidates (plan.actions)
FORCE_ONLY_SHARE = PAPER_FORCE_SWEEP / (PAPER_RANDOM_CANDIDATES + PAPER_FORCE_SWEEP)
DRAW_STREAM = 0x7465  # a stream of its own: the batch order and crops are unchanged


class TeacherTargets:
    """The dense targets of one student run: the teacher, the data's objects and world."""

    def __init__(self, cfg, roots: list[Path], sim_config: dict | None):
        ckpt = load_checkpoint(cfg.teacher, variant=VARIANT)
        self.teacher: TreeTeacher = model_from_checkpoint(ckpt)
        self.m, self.weight, self.seed = cfg.teacher_actions, cfg.teacher_weight, cfg.draw_seed
        self.props = {n: object_properties(o) for n, o in data_objects(roots).items()}
        self.sim = SimConfig.from_dict(sim_config) if sim_config else SimConfig()
        self.ranges = self.sim.action_ranges()

    def draw(self, pose: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``m`` candidates (dx, dy, dz, dyaw, absolute force) as the planner draws them,
        cut to the workspace from ``pose`` (the state's measured pose)."""
        c = rng.uniform(self.ranges.low, self.ranges.high, size=(self.m, 5))
        c[rng.random(self.m) < FORCE_ONLY_SHARE, :4] = 0.0
        return self.sim.workspace.clip_motion(pose, c)

    def targets(self, batch: dict, it: int) -> tuple[torch.Tensor, torch.Tensor]:
        """(action vectors (B * m, 13), the teacher's probabilities (B * m,)) for a batch."""
        rng = np.random.default_rng([self.seed, it, DRAW_STREAM])
        poses = batch[F.POSE].numpy().astype(np.float64)
        force0 = batch[F.FORCE_BEFORE].numpy().astype(np.float64)
        vectors, feats = [], []
        for b, name in enumerate(batch[F.OBJECT_NAME]):
            c = self.draw(poses[b], rng)
            vectors.append(action_vectors(c, poses[b], force0[b]))
            change = np.column_stack([c[:, :4], c[:, 4] - force0[b]])
            feats.append(
                teacher_features(
                    batch[F.OBJECT_POSE][b].numpy(),
                    batch[F.GRIPPER_POSE_TRUE][b].numpy(),
                    self.props[name],
                    change,
                    force0[b],
                )
            )
        probs = self.teacher.probability(np.concatenate(feats))
        return torch.from_numpy(np.concatenate(vectors)), torch.from_numpy(probs).float()

    def loss(self, net, state: torch.Tensor, batch: dict, it: int) -> torch.Tensor:
        """``teacher_weight`` x the cross-entropy of the network's scores of the drawn actions
        (``state``: the batch's encoded states) against the teacher's probabilities."""
        vectors, probs = self.targets(batch, it)
        logits = net.score(state.repeat_interleave(self.m, dim=0), vectors.to(state.device))
        return self.weight * nnf.binary_cross_entropy_with_logits(
            logits.float(), probs.to(logits.device)
        )


def student_dataset(roots, kinds, label, teacher: str) -> GraspDataset:
    """The training data, with the privileged fields when a teacher reads them."""
    return GraspDataset(roots, kinds, label=label, privileged=bool(teacher))
