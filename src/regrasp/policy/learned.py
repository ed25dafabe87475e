"""The learned policy: the action-conditional model plus the planner (paper, section IV-B).

Each step encodes the observation once, scores the planner's candidates, executes the chosen
regrasp (move, close with its force) and, when the chosen action's calibrated success
probability is above the threshold (0.9), lifts as part of that regrasp. With ``touch_first``
the close from open fingers never lifts (not in the paper). Also not the paper's:
``stay_near_start`` bounds the regrasps to the start's neighbourhood, and ``unsure_fallback``
decides what happens at the regrasp limit (docs/model.md). `run-hw` builds the paper's
policy: a real robot would have to move the arm out of its camera's view before it looked
again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from regrasp import fields as F
from regrasp.errors import ConfigError
from regrasp.model.network import VisuoTactileNet
from regrasp.plan.actions import action_vectors, start_support_bounds
from regrasp.plan.objectives import pessimistic_value
from regrasp.plan.scoring import FastScorer
from regrasp.plan.search import CEMSearch, RandomSearch
from regrasp.policy.base import LIFT_RULES, UNSURE_FALLBACKS, Action
from regrasp.policy.baselines import CylinderPolicy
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
    # Not the paper's: with "keep_unless_better" a closed grasp is also lifted as it is when
    # no regrasp is predicted to beat keeping it by more than ``lift_margin`` (in the
    # planner's objective: mean - kappa x std for the pessimistic one), a lift rule for
    # calibrated models that are never 90% sure. "threshold": the paper's rule alone.
    lift_rule: str = "threshold"
    lift_margin: float = 0.0
    # Not the paper's: every regrasp's result stays within one regrasp's range of the
    # episode's start pose (``plan.actions.start_support_bounds``), where the training data's
    # grasps are; the paper's planner may walk 2 cm further at each regrasp.
    stay_near_start: bool = False
    # Not the paper's: with "cylinder", a policy that has closed ``fallback_after_closes``
    # times without being sure looks again (``Action.refit``: its regrasps may have pushed the
    # object) and from then on is the cylinder baseline: the new fit's centroid, 10 N, lift.
    # "lift": the paper's, the regrasp limit lifts the grasp it has.
    unsure_fallback: str = "lift"
    fallback_after_closes: int = 10  # the evaluation's regrasp limit (its --max-regrasps)

    def __post_init__(self) -> None:
        if self.lift_rule not in LIFT_RULES:
            raise ConfigError("lift_rule", f"must be one of {LIFT_RULES}, got {self.lift_rule!r}")
        if self.unsure_fallback not in UNSURE_FALLBACKS:
            raise ConfigError("unsure_fallback", f"must be one of {UNSURE_FALLBACKS}, got "
                                                 f"{self.unsure_fallback!r}")  # fmt: skip
        if self.fallback_after_closes < 0:
            raise ConfigError("fallback_after_closes",
                              f"must be at least 0, got {self.fallback_after_closes}")  # fmt: skip
        self.scorer = FastScorer(self.model, precision=self.precision)
        self._moved: np.ndarray | None = None  # since the episode's start (stay_near_start)
        self._cylinder = CylinderPolicy(sim=self.sim)  # the unsure fallback
        self._closes, self._looking_again, self._fallen_back = 0, False, False

    def start(self, scene_points, camera_pos, rng) -> np.ndarray:
        if self._looking_again:  # the fallback's fresh look (act asked for it)
            self._looking_again, self._fallen_back = False, True
            return self._cylinder.start(scene_points, camera_pos, rng)
        self._closes, self._fallen_back = 0, False  # a new episode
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

    def bounds(self, closed: bool):
        """The candidates' (low, high) for this decision (None: the whole range). An episode
        starts with open fingers; the motions this policy commanded since then are summed
        (the measured pose lags the commanded one when the pads press on something; a motion
        the workspace cuts short counts in full, which errs towards the start)."""
        if not self.stay_near_start:
            return None
        if not closed or self._moved is None:
            self._moved = np.zeros(4)
        return start_support_bounds(self.search.ranges, self._moved)

    def act(self, observation: dict, rng: np.random.Generator) -> Action:
        if self._fallen_back:
            return self._cylinder.act(observation, rng)
        if self.unsure_fallback == "cylinder" and self._closes >= self.fallback_after_closes:
            self._looking_again = True
            return Action(np.zeros(4), 0.0, False, refit=True)
        current = np.array([0.0, 0.0, 0.0, 0.0, self.force_now(observation)])
        score = self.score_fn(observation, members=True)
        closed = float(observation[F.FORCE][0]) > 0.0
        decision = self.search.plan(score, rng, current, self.bounds(closed))
        if self.lift_rule == "keep_unless_better" and closed:
            kappa = self.search.kappa if self.search.objective == "pessimistic" else 0.0
            keep = score(current[None])
            best = decision.probability - kappa * decision.spread
            if pessimistic_value(keep, kappa)[0] >= best - self.lift_margin:
                return Action(np.zeros(4), current[4], True, float(keep.mean()), keep_grasp=True)
        a = decision.action
        if self.stay_near_start:
            self._moved += a[:4]
        lift = decision.probability > self.threshold
        if self.touch_first and not closed:
            lift = False
        self._closes += 1
        return Action(a[:4].copy(), float(a[4]), lift, decision.probability)
