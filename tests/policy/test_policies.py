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
from regrasp.policy.config import PolicyConfig
from regrasp.policy.learned import LearnedPolicy, Phase

EAGER, NEVER = 1e-9, 1 - 1e-9  # thresholds any prediction is above / no prediction reaches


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
    eager = LearnedPolicy(_model(), PolicyConfig(threshold=EAGER), search=small)
    ep = run_episode(world, eager, "cup", rng, max_regrasps=5)
    assert ep.regrasps == 0 and not ep.forced_lift
    never = LearnedPolicy(_model(), PolicyConfig(threshold=NEVER), search=small)
    ep = run_episode(world, never, "cup", np.random.default_rng(2), max_regrasps=3)
    assert ep.forced_lift and ep.regrasps == 3  # stopped by the limit, then lifted
    action = never.act(world.observe(), np.random.default_rng(3))
    assert not action.lift and 0.0 <= action.predicted_success <= 1.0


def test_an_unsure_policy_looks_again_and_grasps_as_the_cylinder_baseline_at_its_limit(world):
    """Never sure: three regrasps, then, instead of lifting the grasp it
    doubts, a fresh look and the cylinder baseline's grasp of the new fit (centroid, 10 N)."""
    small = RandomSearch(n_random=50, n_force_sweep=10)
    config = PolicyConfig(threshold=NEVER, unsure_fallback="cylinder", max_regrasps=3)
    policy = LearnedPolicy(_model(), config, search=small)
    ep = run_episode(world, policy, "cup", np.random.default_rng(2), max_regrasps=3)
    assert ep.refits == 1 and ep.regrasps == 3 and not ep.forced_lift and ep.force_n == 10.0
    assert [a["predicted_success"] is None for a in ep.actions] == [False] * 3 + [True]
    assert ep.success  # the cup is held at its middle with 10 N (the cylinder test)
    p, pose = world.object_position(), world.pose()
    assert abs(pose[0] - p[0]) < 0.02 and abs(pose[1] - p[1]) < 0.02
    # the next episode is the learned policy's again, and the paper's rule is the default
    again = run_episode(world, policy, "cup", np.random.default_rng(3), max_regrasps=3)
    assert again.refits == 1 and [a["predicted_success"] is None for a in again.actions][0] is False
    paper = LearnedPolicy(_model(), PolicyConfig(threshold=NEVER), search=small)
    ep = run_episode(world, paper, "cup", np.random.default_rng(2), max_regrasps=3)
    assert ep.refits == 0 and ep.forced_lift
    with pytest.raises(ConfigError, match="unsure_fallback"):
        PolicyConfig(unsure_fallback="cylindre")


def test_a_policy_may_look_again_only_once_an_episode(world):
    class Restless(CylinderPolicy):
        def act(self, observation, rng):
            return Action(np.zeros(4), 10.0, False, refit=True)

    with pytest.raises(RegraspError, match="more than 1 time"):
        run_episode(world, Restless(), "cup", np.random.default_rng(0))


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

    search = RandomSearch(n_random=200, n_force_sweep=0)
    paper = LearnedPolicy(_model(), search=search)
    near = LearnedPolicy(_model(), PolicyConfig(stay_near_start=True), search=search)
    paper.score_fn = near.score_fn = fake_score_fn
    assert walk(paper) < -0.075  # four regrasps of almost -2 cm
    assert -0.0201 < walk(near) < -0.019  # one, then no lower
    assert -0.0201 < walk(near) < -0.019  # a new episode starts again from its open fingers


def test_reset_begins_an_episode_and_start_refuses_a_second_one_without_it(world):
    """The phases are explicit: start() after reset() gives the first pose; a second start()
    without reset() (a runner that forgot it) is refused instead of guessed."""
    policy = LearnedPolicy(_model(), search=RandomSearch(n_random=20, n_force_sweep=0))
    assert policy.phase is Phase.NEW
    ep = run_episode(world, policy, "cup", np.random.default_rng(0), max_regrasps=1)
    assert ep.regrasps <= 1 and policy.phase is Phase.REGRASPING
    with pytest.raises(RegraspError, match="call reset"):
        policy.start(world.scene_point_cloud(), world.front_camera_pose()[0], None)
    policy.reset()
    assert policy.phase is Phase.NEW and policy._closes == 0


def test_an_episode_after_a_fallback_is_the_learned_policys_again(world):
    """reset() leaves the fallen-back phase: the next episode's first regrasp is predicted."""
    config = PolicyConfig(threshold=NEVER, unsure_fallback="cylinder", max_regrasps=1)
    policy = LearnedPolicy(_model(), config, search=RandomSearch(n_random=20, n_force_sweep=0))
    run_episode(world, policy, "cup", np.random.default_rng(2), max_regrasps=1)
    assert policy.phase is Phase.FALLEN_BACK
    policy.reset()
    assert policy.phase is Phase.NEW


def test_the_planner_scores_each_motion_as_the_workspace_cuts_it():
    """At the table a model that prefers moving down is asked about the motions that can be
    run (dz no lower than the table), and commands one; higher up the whole range is free.
    The training data store the cut motions, so an uncut one is a state-action pair the
    model never saw."""
    from regrasp import fields as F
    from regrasp.sim.config import SimConfig

    z_min = SimConfig().workspace.z_range_m[0]
    policy = LearnedPolicy(_model(), search=RandomSearch(n_random=300, n_force_sweep=0))
    seen = []

    class Recorder:  # the scorer: records the vectors, prefers the lowest motion
        def encode(self, observation):
            return None

        def member_probabilities(self, state, vectors):
            seen.append(vectors.copy())
            return (0.5 - 10.0 * vectors[:, 2])[None, :]

    policy.scorer = Recorder()

    def act_at(z_m):
        seen.clear()
        pose = np.array([0.0, 0.0, z_m, 0.0], dtype=np.float32)
        obs = {F.FORCE: np.array([10.0], dtype=np.float32), F.POSE: pose}
        return policy.act(obs, np.random.default_rng(0)), np.concatenate(seen)[:, 2]

    action, dz = act_at(z_min + 0.005)  # 5 mm above the lowest pad height
    assert dz.min() > -0.005 - 1e-5 and (dz < -0.0049).mean() > 0.3  # cut, not dropped
    assert -0.005 - 1e-5 < action.motion[2] < -0.0049
    action, dz = act_at(0.10)
    assert dz.min() < -0.019 and action.motion[2] < -0.019
