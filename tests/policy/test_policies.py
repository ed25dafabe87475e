"""Policies in closed loop: the cylinder baseline, lifting only above the threshold, the
regrasp limit, and the random baseline's stability classifier."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from regrasp.errors import ConfigError, RegraspError
from regrasp.evaluate.episode import run_episode
from regrasp.model.config import model_config
from regrasp.model.network import VisuoTactileNet
from regrasp.plan.search import RandomSearch
from regrasp.policy.base import Action
from regrasp.policy.baselines import CylinderPolicy, RandomRegraspPolicy
from regrasp.policy.learned import LearnedPolicy


def test_cylinder_baseline_grasps_the_centroid_with_10_n(world):
    rng = np.random.default_rng(0)
    ep = run_episode(world, CylinderPolicy(), "cup", rng)
    assert ep.regrasps == 0 and ep.force_n == 10.0 and not ep.forced_lift
    assert ep.success  # a 215 g cup at mu 0.8 is held with 10 N at its middle
    p = world.object_position()
    assert abs(world.pose()[0] - p[0]) < 0.02 and abs(world.pose()[1] - p[1]) < 0.02


def _model():
    torch.manual_seed(0)
    return VisuoTactileNet(model_config("tiny", "tactile_vision")).eval()


def test_learned_policy_lifts_only_above_the_threshold(world):
    small = RandomSearch(n_random=50, n_force_sweep=10)
    rng = np.random.default_rng(1)
    eager = LearnedPolicy(_model(), small, threshold=0.0)
    ep = run_episode(world, eager, "cup", rng, max_regrasps=5)
    assert ep.regrasps == 0 and not ep.forced_lift
    never = LearnedPolicy(_model(), small, threshold=1.01)
    ep = run_episode(world, never, "cup", np.random.default_rng(2), max_regrasps=3)
    assert ep.forced_lift and ep.regrasps == 3  # stopped by the limit, then lifted
    action = never.act(world.observe(), np.random.default_rng(3))
    assert not action.lift and 0.0 <= action.predicted_success <= 1.0


def test_an_unsure_policy_looks_again_and_grasps_as_the_cylinder_baseline_at_its_limit(world):
    """Never sure (threshold above 1): three regrasps, then, instead of lifting the grasp it
    doubts, a fresh look and the cylinder baseline's grasp of the new fit (centroid, 10 N)."""
    small = RandomSearch(n_random=50, n_force_sweep=10)
    policy = LearnedPolicy(_model(), small, threshold=1.01, unsure_fallback="cylinder",
                           fallback_after_closes=3)  # fmt: skip
    ep = run_episode(world, policy, "cup", np.random.default_rng(2), max_regrasps=3)
    assert ep.refits == 1 and ep.regrasps == 3 and not ep.forced_lift and ep.force_n == 10.0
    assert [a["predicted_success"] is None for a in ep.actions] == [False] * 3 + [True]
    assert ep.success  # the cup is held at its middle with 10 N (the cylinder test)
    p, pose = world.object_position(), world.pose()
    assert abs(pose[0] - p[0]) < 0.02 and abs(pose[1] - p[1]) < 0.02
    # the next episode is the learned policy's again, and the paper's rule is the default
    again = run_episode(world, policy, "cup", np.random.default_rng(3), max_regrasps=3)
    assert again.refits == 1 and [a["predicted_success"] is None for a in again.actions][0] is False
    paper = LearnedPolicy(_model(), small, threshold=1.01)
    ep = run_episode(world, paper, "cup", np.random.default_rng(2), max_regrasps=3)
    assert ep.refits == 0 and ep.forced_lift
    with pytest.raises(ConfigError, match="unsure_fallback"):
        LearnedPolicy(_model(), small, unsure_fallback="cylindre")


def test_a_policy_may_look_again_only_once_an_episode(world):
    class Restless(CylinderPolicy):
        def act(self, observation, rng):
            return Action(np.zeros(4), 10.0, False, refit=True)

    with pytest.raises(RegraspError, match="more than 1 time"):
        run_episode(world, Restless(), "cup", np.random.default_rng(0))


def test_touch_first_lifts_only_after_a_contact_was_seen(world):
    small = RandomSearch(n_random=50, n_force_sweep=10)
    policy = LearnedPolicy(_model(), small, threshold=0.0, touch_first=True)
    ep = run_episode(world, policy, "cup", np.random.default_rng(1), max_regrasps=5)
    assert ep.regrasps == 1 and not ep.forced_lift  # closed once without lifting, then lifted
    assert [a["lift"] for a in ep.actions] == [False, True]


@pytest.mark.parametrize("p_stable, regrasps", [(1.0, 0), (0.0, 3)])
def test_random_baseline_regrasps_until_the_classifier_agrees(world, p_stable, regrasps):
    calls = []

    def stable(obs):
        calls.append(float(obs["force"][0]))
        return p_stable

    policy = RandomRegraspPolicy(stable=stable, threshold=0.9, max_attempts=4)
    ep = run_episode(world, policy, "cup", np.random.default_rng(4), max_regrasps=10)
    # the first close is attempt 1; then lift the grasp at once, or after attempt 4
    assert ep.regrasps == regrasps and all(f > 0 for f in calls)


@pytest.mark.parametrize("keep_p, best_p, margin, kept", [
    (0.60, 0.62, 0.05, True),   # no regrasp beats keeping by more than the margin
    (0.60, 0.62, 0.00, False),  # one does
    (0.70, 0.62, 0.00, True),
])  # fmt: skip
def test_keep_unless_better_lifts_a_closed_grasp_no_regrasp_beats(keep_p, best_p, margin, kept):
    from regrasp import fields as F

    policy = LearnedPolicy(_model(), RandomSearch(n_random=50, n_force_sweep=0),
                           lift_rule="keep_unless_better", lift_margin=margin)  # fmt: skip

    def fake_score_fn(observation, members=False):
        def score(c):
            keep = np.all(c[:, :4] == 0, axis=1) & (c[:, 4] == 12.0)
            return np.where(keep, keep_p, best_p)[None, :]

        return score

    policy.score_fn = fake_score_fn
    closed = {F.FORCE: np.array([12.0], dtype=np.float32)}
    action = policy.act(closed, np.random.default_rng(0))
    assert action.keep_grasp is kept and (action.lift or not kept)
    if kept:
        assert not action.motion.any() and action.force_n == 12.0
        assert action.predicted_success == pytest.approx(keep_p)
    # open fingers: nothing to keep, the planner's regrasp closes them
    opened = policy.act({F.FORCE: np.array([0.0], dtype=np.float32)}, np.random.default_rng(0))
    assert not opened.keep_grasp
    paper = LearnedPolicy(_model(), RandomSearch(n_random=50, n_force_sweep=0))
    paper.score_fn = fake_score_fn
    assert not paper.act(closed, np.random.default_rng(0)).keep_grasp
    with pytest.raises(ValueError, match="lift_rule must be one of"):
        LearnedPolicy(_model(), lift_rule="sometimes")


def test_stay_near_start_stops_the_walk_down_the_paper_planner_makes():
    """A model that always prefers moving down (what the paper-cpu models learned) walks
    the paper's planner 2 cm lower at every regrasp; near the start it goes down once, also
    when the measured pose does not follow (pads pressing on the table)."""
    from regrasp import fields as F

    def fake_score_fn(observation, members=False):
        return lambda c: (0.5 - 10.0 * c[:, 2])[None, :]  # the lower the better

    def walk(policy, steps=4):
        stuck = np.array([0.0, 0.0, 0.10, 0.0], dtype=np.float32)  # the measured pose
        force, dz = 0.0, 0.0  # the episode starts with open fingers
        for _ in range(steps):
            obs = {F.FORCE: np.array([force], dtype=np.float32), F.POSE: stuck}
            action = policy.act(obs, np.random.default_rng(0))
            force, dz = action.force_n, dz + action.motion[2]
        return dz

    paper = LearnedPolicy(_model(), RandomSearch(n_random=200, n_force_sweep=0))
    near = LearnedPolicy(_model(), RandomSearch(n_random=200, n_force_sweep=0),
                         stay_near_start=True)  # fmt: skip
    paper.score_fn = near.score_fn = fake_score_fn
    assert walk(paper) < -0.075  # four regrasps of almost -2 cm
    assert -0.0201 < walk(near) < -0.019  # one, then no lower
    assert -0.0201 < walk(near) < -0.019  # a new episode starts again from its open fingers
