"""The learned policy: the action-conditional model plus the planner (paper, section IV-B).

Each step encodes the observation once, scores the planner's candidates, executes the chosen
regrasp (move, close with its force) and, when the chosen action's calibrated success
probability is above the threshold (0.9), lifts as part of that regrasp. What it does
besides is its ``PolicyConfig`` (``policy.config``: the recipes ``paper`` and
``recommended``). An episode runs through explicit phases (``Phase``); ``reset()`` starts
a new one.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from regrasp import fields as F
from regrasp.errors import RegraspError
from regrasp.model.network import VisuoTactileNet
from regrasp.plan.actions import action_vectors, start_support_bounds
from regrasp.plan.scoring import FastScorer
from regrasp.plan.search import CEMSearch, RandomSearch
from regrasp.policy.base import Action
from regrasp.policy.baselines import CylinderPolicy
from regrasp.policy.config import PolicyConfig
from regrasp.sim.config import SimConfig
from regrasp.sim.cylinder import fitted_cylinder
from regrasp.sim.episode import first_grasp_pose


class Phase(enum.Enum):
    """Where a learned policy is in its episode."""

    NEW = "new"  # after reset(): start() gives the first pose
    REGRASPING = "regrasping"  # the planner chooses each regrasp
    LOOKING_AGAIN = "looking_again"  # asked for a fresh look (unsure fallback): start() again
    FALLEN_BACK = "fallen_back"  # the cylinder baseline's grasp from the fresh look


def planner_of(config: PolicyConfig, sim: SimConfig) -> RandomSearch | CEMSearch:
    """The search ``config`` names, over the ranges of the world ``sim``."""
    ranges = sim.action_ranges()
    if config.search == "cem":
        return CEMSearch(
            ranges=ranges,
            objective=config.objective,
            kappa=config.kappa,
            trust_region=config.trust_region,
        )
    return RandomSearch(
        ranges=ranges, objective=config.objective, threshold=config.threshold, kappa=config.kappa
    )


@dataclass
class LearnedPolicy:
    model: VisuoTactileNet
    config: PolicyConfig = field(default_factory=PolicyConfig)
    sim: SimConfig = field(default_factory=SimConfig)  # the world the model was trained in
    name: str = "learned"
    search: RandomSearch | CEMSearch | None = None  # None: the one ``config`` names

    def __post_init__(self) -> None:
        if self.search is None:
            self.search = planner_of(self.config, self.sim)
        self.scorer = FastScorer(self.model, precision=self.config.precision)
        self._cylinder = CylinderPolicy(sim=self.sim)  # the unsure fallback
        self.reset()

    def reset(self) -> None:
        """A new episode: the next ``start`` gives the first pose, no close made yet."""
        self.phase = Phase.NEW
        self._closes = 0
        self._moved = np.zeros(4)  # commanded motion since the episode's start (stay_near_start)

    def start(self, scene_points, camera_pos, rng) -> np.ndarray:
        if self.phase is Phase.LOOKING_AGAIN:  # the fallback's fresh look (act asked for it)
            self.phase = Phase.FALLEN_BACK
            return self._cylinder.start(scene_points, camera_pos, rng)
        if self.phase is not Phase.NEW:
            raise RegraspError(
                f"policy {self.name!r}: start() in phase {self.phase.value}; "
                "call reset() to begin an episode"
            )
        self.phase = Phase.REGRASPING
        return first_grasp_pose(fitted_cylinder(scene_points, camera_pos, rng), rng, self.sim)

    def force_now(self, observation: dict) -> float:
        """The grasp force the candidates' force changes are relative to (N)."""
        force = float(observation[F.FORCE][0])
        if force <= 0.0:
            # Open fingers: training saw this state only as a released grasp, whose force
            # change is relative to the released force (4-25 N); take the range's middle.
            force = float(np.mean(self.search.ranges.force_range_n))
        return force

    def executed(self, observation: dict, candidates: np.ndarray) -> np.ndarray:
        """The candidates (N, 5) as the robot would run them from this observation's pose:
        each motion cut where it would leave the workspace (the table for z), as every
        regrasp is (``sim.episode.regrasp``) and as the training data store them."""
        return self.sim.workspace.clip_motion(observation[F.POSE], candidates)

    def score_fn(self, observation: dict, members: bool = False):
        """``score(candidates (N, 5)) -> calibrated success probabilities (N,)`` for this
        observation, its state encoded once, each candidate scored as it would be run
        (``executed``); with ``members`` each ensemble member's, (K, N) (K = 1 for a single
        model)."""
        state = self.scorer.encode(observation)
        pose = np.asarray(observation[F.POSE], dtype=float)
        force_now = self.force_now(observation)
        scored = self.scorer.member_probabilities if members else self.scorer.probabilities

        def score(candidates: np.ndarray) -> np.ndarray:
            run = self.executed(observation, candidates)
            return scored(state, action_vectors(run, pose, force_now))

        return score

    def bounds(self):
        """The candidates' (low, high) for this decision (None: the whole range). The motions
        this policy commanded since the episode's start are summed (the measured pose lags
        the commanded one when the pads press on something); each as cut to the workspace
        from the measured pose (``executed``)."""
        if not self.config.stay_near_start:
            return None
        return start_support_bounds(self.search.ranges, self._moved)

    def act(self, observation: dict, rng: np.random.Generator) -> Action:
        """The next regrasp; in phase NEW (a grasp someone else made, as in the on-policy
        collection) the episode starts here."""
        if self.phase is Phase.FALLEN_BACK:
            return self._cylinder.act(observation, rng)
        if self.phase is Phase.LOOKING_AGAIN:
            raise RegraspError(f"policy {self.name!r} asked for a fresh look; call start()")
        self.phase = Phase.REGRASPING
        cfg = self.config
        if cfg.unsure_fallback == "cylinder" and self._closes >= cfg.max_regrasps:
            self.phase = Phase.LOOKING_AGAIN
            return Action(np.zeros(4), 0.0, False, refit=True)
        if float(observation[F.FORCE][0]) <= 0.0:  # open fingers: the start of the walk
            self._moved = np.zeros(4)
        current = np.array([0.0, 0.0, 0.0, 0.0, self.force_now(observation)])
        score = self.score_fn(observation, members=True)
        decision = self.search.plan(score, rng, current, self.bounds())
        a = self.executed(observation, decision.action)  # the motion that was scored
        if cfg.stay_near_start:
            self._moved += a[:4]
        self._closes += 1
        return Action(
            a[:4].copy(), float(a[4]), decision.probability > cfg.threshold, decision.probability
        )
