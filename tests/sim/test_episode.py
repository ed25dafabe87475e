"""The episode's mechanics (regrasp.sim.episode): the pick approach and the regrasp step."""

from __future__ import annotations

import numpy as np

from regrasp.sim.episode import approach, regrasp


def test_pick_approach_comes_straight_down_beside_the_object(world):
    """A pick from above: the open fingers (110 mm apart) come down beside a 70 mm cup, so the
    cup does not move; below the home height the gripper moves only vertically, yaw already
    set (a diagonal path from the home pose swept fingers into objects: docs/sim.md)."""
    x, y, yaw = 0.05, -0.03, 1.0
    world.reset("cup", (x, y, 0.4))
    before = world.object_com()
    poses: list[np.ndarray] = []
    world.frame_interval_s = 0.02
    world.frame_hook = lambda w: poses.append(w.pose())
    try:
        approach(world, [x, y, 0.05, yaw])
    finally:
        world.frame_hook, world.frame_interval_s = None, 0.1
    assert np.linalg.norm(world.object_com() - before) < 1e-3
    home = world.config.gripper.home_z_m
    low = [p for p in poses if p[2] < home - 0.01]
    assert len(low) > 10 and abs(world.pose()[2] - 0.05) < 2e-3
    assert max(np.hypot(p[0] - x, p[1] - y) for p in low) < 2e-3
    assert max(abs(p[3] - yaw) for p in low) < 0.02


def test_regrasp_cuts_the_motion_at_the_floor_and_the_force_to_the_range(world):
    world.reset("cup", (0.0, 0.0, 0.0))
    approach(world, [0.0, 0.0, 0.015, 0.0])
    z_min = world.config.workspace.z_range_m[0]
    done = regrasp(world, [0.0, 0.0, -0.02, 0.0], 30.0, lift=False)
    assert done.force_n == world.config.gripper.max_force_n and done.success is None
    assert z_min <= world.commanded_pose()[2] < z_min + 1e-5  # the pads stop at the floor
    assert abs(done.motion[2] - (world.commanded_pose()[2] - 0.015)) < 1e-9
    assert world.force_command_n == done.force_n
