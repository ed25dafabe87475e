"""The paper's planner asking the privileged teacher: the learnable ceiling.

It is the learned policy (``policy.learned``: the same search, candidates, lift threshold and
regrasp limit) with the teacher's score in place of the network's. The teacher reads the
simulator's state, which the evaluation adds to its observation (``reads_world_state``,
``sim.privileged.privileged_observation``); on a real robot there is none, and it refuses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from regrasp import fields as F
from regrasp.errors import RegraspError
from regrasp.model.teacher import score_actions
from regrasp.policy.baselines import CylinderPolicy
from regrasp.policy.learned import LearnedPolicy, planner_of


@dataclass
class TeacherPolicy(LearnedPolicy):
    reads_world_state: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if self.search is None:
            self.search = planner_of(self.config, self.sim)
        self._cylinder = CylinderPolicy(sim=self.sim)  # the unsure fallback
        self.reset()

    def score_fn(self, observation: dict, members: bool = False):
        """``score(candidates (N, 5)) -> the teacher's success probabilities (N,)`` (``(1,
        N)`` with ``members``), each candidate as it would be run (``executed``)."""
        missing = [k for k in (F.OBJECT_POSE, F.OBJECT_PROPERTIES) if k not in observation]
        if missing:
            raise RegraspError(
                f"policy {self.name!r} reads the simulator's state ({', '.join(missing)}), "
                "which this observation lacks: a teacher runs in simulation only"
            )
        force_now = self.force_now(observation)

        def score(candidates: np.ndarray) -> np.ndarray:
            run = self.executed(observation, candidates)
            change = np.column_stack([run[:, :4], run[:, 4] - force_now])
            p = score_actions(self.model, observation, change, force_now)
            return p[None] if members else p

        return score
