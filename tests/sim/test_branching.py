"""Exact branching: from a saved state, a regrasp is bit for bit the regrasp the straight run
made (observations, tactile frames included, the outcome and the trajectory), whatever ran
between the save and the restore. Counterfactual data stand on this."""

from __future__ import annotations

import numpy as np

from regrasp.sim.episode import regrasp

MOTION, FORCE = np.array([0.004, -0.003, -0.006, 0.15]), 14.0
OTHER = np.array([-0.01, 0.008, 0.01, -0.2]), 6.0


def _closed(world):
    world.reset("cup", (0.01, 0.0, 0.2))
    world.move_to([0.01, 0.0, 0.05, 0.3])
    world.close(9.0)


def _after(world, motion, force):
    seen = {}
    done = regrasp(world, motion, force, lift=True, on_grasp=lambda: seen.update(world.observe()))
    return done, seen, world.get_state()["physics"].copy()


def test_a_branch_is_the_straight_run(world):
    _closed(world)
    state = world.get_state()
    before = world.observe()
    straight, seen, physics = _after(world, MOTION, FORCE)
    _after(world, *OTHER)  # another branch runs in between
    world.reset("ball")  # and another object entirely
    world.reset_to(state)
    again = world.observe()
    for key in before:
        np.testing.assert_array_equal(again[key], before[key], err_msg=key)
    branch, seen_b, physics_b = _after(world, MOTION, FORCE)
    assert (branch.success, branch.force_n) == (straight.success, straight.force_n)
    np.testing.assert_array_equal(branch.motion, straight.motion)
    for key in seen:
        np.testing.assert_array_equal(seen_b[key], seen[key], err_msg=key)
    np.testing.assert_array_equal(physics_b, physics)


def test_the_pad_force_read_after_a_restore_is_the_steps(world):
    """The step's derived contact forces come back with the state (an mj_forward at the
    restored state computed them about 2e-5 N apart)."""
    _closed(world)
    state = world.get_state()
    grip = world.grip()
    assert grip.touch_left or grip.touch_right
    world.open()
    world.reset_to(state)
    assert world.grip() == grip  # exactly, not to 2e-5 N
