"""On-policy counterfactual rounds: the states a learned policy reaches, branched K ways.

A trial places its object, lets the policy start from open fingers as in an evaluation
episode (``evaluate.episode.run_placed``) and make ``depth`` closes of its own without
lifting, ``depth`` uniform in 1..``max_depth`` + 1 (the first close and up to ``max_depth``
regrasps; fewer when the policy would lift sooner: its lift state is the one branched). From
that state, saved exactly, K regrasps run to their outcomes: branch 0 is the policy's own next
choice (a random one with probability ``exploration``), branches 1..K-1 the paper's random
regrasps. Every number comes from ``default_rng([seed, trial_id])`` and, for branch k > 0,
``default_rng([seed, trial_id, k])``: a trial is a function of its id and the checkpoint.
"""

from __future__ import annotations

import numpy as np

from regrasp.collect.protocol import (
    CollectConfig,
    TrialResult,
    _regrasp_trial,
    _state,
    mark_branch,
    sample_action,
)
from regrasp.sim.episode import approach, place_object, regrasp
from regrasp.sim.world import World


def run_policy_branched_trial(
    world: World, trial_id: int, cfg: CollectConfig, policy
) -> list[TrialResult]:
    """Trial ``trial_id``: the state ``policy`` reaches, then ``cfg.branches`` regrasps of it
    (branch 0 the policy's choice, the others random), each with its three examples."""
    rng = np.random.default_rng([cfg.seed, trial_id])
    names = world.objects.names()
    name = names[int(rng.integers(len(names)))]
    world.set_gel(trial_id % cfg.trial.gels)
    place_object(world, name, rng)
    depth = 1 + int(rng.integers(cfg.on_policy.max_depth + 1))
    obs, chosen = _reach(world, policy, depth, rng)
    force0 = float(world.force_command_n)
    s_grasp = _state(obs, force0)
    saved = world.get_state()
    results, release = [], None
    for k in range(cfg.branches):
        if k > 0:
            world.reset_to(saved)
            rng = np.random.default_rng([cfg.seed, trial_id, k])
        motion, force1 = sample_action(rng, world.config, world.commanded_pose())
        if k == 0 and rng.random() >= cfg.on_policy.exploration:
            motion, force1 = _regrasp_of(chosen or policy.act(obs, rng), force0)
        result = _regrasp_trial(
            world, trial_id, cfg, name, None, s_grasp, force0, motion, force1, release
        )
        release = mark_branch(result, trial_id, k)
        results.append(result)
    return results


def _reach(world: World, policy, closes: int, rng: np.random.Generator):
    """Start ``policy`` from open fingers and let it close ``closes`` times without lifting,
    or until the action it picks would lift. Returns (the observation of the state reached,
    that lifting action or None)."""
    policy.reset()
    approach(world, policy.start(world.scene_point_cloud(), world.front_camera_pose()[0], rng))
    done, refits = 0, 0
    while True:
        obs = world.observe()
        if done == closes:
            return obs, None
        action = policy.act(obs, rng)
        if action.refit and refits == 0:  # one fresh look, as an evaluation episode allows
            refits += 1
            world.open()
            approach(
                world, policy.start(world.scene_point_cloud(), world.front_camera_pose()[0], rng)
            )
            continue
        if done > 0 and (action.lift or action.keep_grasp or action.refit):
            return obs, action  # the state the policy would end its episode from
        regrasp(world, action.motion, action.force_n, lift=False)
        done += 1


def _regrasp_of(action, force0: float) -> tuple[np.ndarray, float]:
    """A policy's action as (motion, force); lifting the grasp as it is (or a second fresh
    look) becomes closing again in place with the same force."""
    if action.keep_grasp or action.refit:
        return np.zeros(4), force0
    return np.asarray(action.motion, dtype=np.float64), float(action.force_n)
