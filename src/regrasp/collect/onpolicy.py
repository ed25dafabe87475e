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
    _state,
    place_trial_object,
    run_branches,
)
from regrasp.sim.episode import approach, regrasp
from regrasp.sim.world import World


def run_policy_branched_trial(
    world: World, trial_id: int, cfg: CollectConfig, policy
) -> list[TrialResult]:
    """Trial ``trial_id``: the state ``policy`` reaches, then ``cfg.branches`` regrasps of it
    (branch 0 the policy's choice, the others random), each with its three examples."""
    rng, name = place_trial_object(world, trial_id, cfg)
    depth = 1 + int(rng.integers(cfg.on_policy.max_depth + 1))
    obs, chosen = _reach(world, policy, depth, rng)
    force0 = float(world.force_command_n)

    def first(rng, motion, force1):  # the policy's choice, except in a fraction of states
        if rng.random() < cfg.on_policy.exploration:
            return motion, force1
        return _regrasp_of(chosen or policy.act(obs, rng), force0)

    state = (rng, name, None, force0, _state(obs, force0, world))
    return run_branches(world, trial_id, cfg, cfg.branches, state, first)


def _start(world: World, policy, rng: np.random.Generator) -> None:
    """The policy's start pose from a fresh look, approached with open fingers."""
    approach(world, policy.start(world.scene_point_cloud(), world.believed_camera_pose()[0], rng))


def _reach(world: World, policy, closes: int, rng: np.random.Generator):
    """Start ``policy`` from open fingers and let it close ``closes`` times without lifting,
    or until the action it picks would lift. Returns (the observation of the state reached,
    that lifting action or None)."""
    policy.reset()
    _start(world, policy, rng)
    done, refits = 0, 0
    while True:
        obs = world.observe()
        if done == closes:
            return obs, None
        action = policy.act(obs, rng)
        if action.refit and refits == 0:  # one fresh look, as an evaluation episode allows
            refits += 1
            world.open()
            _start(world, policy, rng)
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
