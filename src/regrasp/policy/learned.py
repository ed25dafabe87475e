"""The learned policy: the action-conditional model plus the planner (paper, section IV-B).

Each step encodes the observation once, scores the planner's candidates, executes the chosen
regrasp (move, close with its force) and, when the chosen action's calibrated success
probability is above the threshold (0.9), lifts as part of that regrasp. With ``touch_first``
the close from open fingers never lifts (not in the paper).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from regrasp import fields as F
from regrasp.model.network import VisuoTactileNet
from regrasp.plan.actions import action_vectors
from regrasp.plan.scoring import FastScorer
from regrasp.plan.search import CEMSearch, RandomSearch
from regrasp.policy.base import Action
from regrasp.sim.config import SimConfig
from regrasp.sim.cylinder import fitted_cylinder
from regrasp.sim.episode import first_grasp_pose


@dataclass
class LearnedPolicy:
    model: VisuoTactileNet
    search: RandomSearch | CEMSearch = field(default_factory=RandomSearch)
    threshold: float = 0.9
    name: str = "learned"
    # Not the paper's: never lift on a close made from open fingers, so that the decision to
    # lift has seen the GelSights in contact at least once.
    touch_first: bool = False
    sim: SimConfig = field(default_factory=SimConfig)  # the world the model was trained in
    precision: str = "auto"  # of the candidate scoring (regrasp.model.config.PRECISIONS)

    def __post_init__(self) -> None:
        self.scorer = FastScorer(self.model, precision=self.precision)

    def start(self, scene_points, camera_pos, rng) -> np.ndarray:
        return first_grasp_pose(fitted_cylinder(scene_points, camera_pos, rng), rng, self.sim)

    def force_now(self, observation: dict) -> float:
        """The grasp force the candidates' force changes are relative to (N)."""
        force = float(observation[F.FORCE][0])
        if force <= 0.0:
            # Open fingers: training saw this state only as a released grasp, whose force
            # change is relative to the released force (4-25 N); take the range's middle.
            force = float(np.mean(self.search.ranges.force_range_n))
        return force

    def score_fn(self, observation: dict, members: bool = False):
        """``score(candidates (N, 5)) -> calibrated success probabilities (N,)`` for this
        observation, its state encoded once; with ``members`` each ensemble member's, (K, N)
        (K = 1 for a single model)."""
        state = self.scorer.encode(observation)
        pose = np.asarray(observation[F.POSE], dtype=float)
        force_now = self.force_now(observation)
        scored = self.scorer.member_probabilities if members else self.scorer.probabilities

        def score(candidates: np.ndarray) -> np.ndarray:
            return scored(state, action_vectors(candidates, pose, force_now))

        return score

    def act(self, observation: dict, rng: np.random.Generator) -> Action:
        current = np.array([0.0, 0.0, 0.0, 0.0, self.force_now(observation)])
        decision = self.search.plan(self.score_fn(observation, members=True), rng, current)
        a = decision.action
        lift = decision.probability > self.threshold
        if self.touch_first and float(observation[F.FORCE][0]) <= 0.0:
            lift = False
        return Action(a[:4].copy(), float(a[4]), lift, decision.probability)
