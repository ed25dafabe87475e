"""The world's physics, sensors and commands, measured in the simulation itself."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from regrasp.collect.labels import PIXEL_CHANGE, visible_change
from regrasp.sim.gelsight import contact_mask


def grasp(world, name, z, force, dx=0.0, dyaw=0.0, lift=True):
    world.reset(name, (0.0, 0.0, 0.0))
    world.move_to([dx, 0.0, z, dyaw])
    world.close(force)
    return world.lift_and_hold() if lift else None


@pytest.mark.parametrize("force_n", [4.0, 10.0, 18.0, 25.0])
def test_force_control_pad_force_within_15_percent(world, force_n):
    grasp(world, "cup", 0.05, force_n, lift=False)
    grip = world.grip()
    assert grip.touch_left and grip.touch_right
    for measured in (grip.force_left_n, grip.force_right_n):
        assert measured == pytest.approx(force_n, rel=0.15)
    assert world.force_command_n == force_n
    # ... and it keeps pressing with that force while the object is lifted and held.
    assert world.lift_and_hold()
    grip = world.grip()
    assert (grip.force_left_n + grip.force_right_n) / 2 == pytest.approx(force_n, rel=0.15)


def test_opening_range(world):
    world.reset("cup")
    assert world.opening_m() == pytest.approx(0.110, abs=2e-3)
    world.move_to([0.15, 0.15, 0.1, 0.0])  # nothing between the fingers
    world.close(10.0)
    assert world.opening_m() < 0.002


def test_heavy_slippery_object_low_force_fails_high_force_holds(world):
    assert not grasp(world, "heavy_slippery", 0.06, 5.0)
    assert grasp(world, "heavy_slippery", 0.06, 20.0)


def test_grasp_that_misses_fails(world):
    assert not grasp(world, "cup", 0.05, 15.0, dx=0.08)


def test_bumping_into_the_object_pushes_it(world):
    """Motions are physical trajectories, not teleports."""
    world.reset("cup", (0.0, 0.0, 0.0))
    world.move_to([0.0, 0.13, 0.03, 0.0])  # fingers open along y, both beside the cup
    start = world.object_position()
    world.move_to([0.0, -0.06, 0.03, 0.0])  # the right finger sweeps through the cup
    assert np.linalg.norm(world.object_position()[:2] - start[:2]) > 0.02


def test_tactile_contact_is_localised_where_the_object_touches(world):
    """A marble grasped 3 mm off the pad centre sideways and 1.5 mm high prints there."""
    world.reset("marble", (0.0, 0.0, 0.0))
    p = world.object_position()
    world.move_to([p[0] + 0.003, p[1], p[2] + 0.0015, 0.0])
    grip = world.close(4.0)
    cfg = world.config.gelsight_left
    px_mm = 14.16 / cfg.height_px
    # Each camera looks at the other finger: image right is world -x on the left pad, +x on
    # the right pad; image up is world up. The marble is at x = -3 mm from the pad centre.
    expected_col_mm = {"left": 3.0, "right": -3.0}
    for side, force in (("left", grip.force_left_n), ("right", grip.force_right_n)):
        depth = world.tactile_depth(side)
        mask = contact_mask(cfg, depth, force, 0.0)
        img, bg = world.tactile_image(side), world.tactile_background(side)
        diff = visible_change(img, bg)  # noise averaged away, as the label detector does
        rows, cols = np.nonzero(mask)
        assert 0.02 < mask.mean() < 0.5
        row_mm = (rows.mean() - (cfg.height_px - 1) / 2) * px_mm  # + is down
        col_mm = (cols.mean() - (cfg.width_px - 1) / 2) * px_mm
        assert row_mm == pytest.approx(1.5, abs=0.7), side
        assert col_mm == pytest.approx(expected_col_mm[side], abs=0.7), side
        near = ndimage.binary_dilation(mask, iterations=12)
        assert diff[~near].mean() < 2.0  # the sensor's noise, averaged
        assert diff[mask].mean() > 5 * max(diff[~near].mean(), 1.0)
        assert (diff > PIXEL_CHANGE)[~near].mean() < 1e-3  # no visible change elsewhere


def test_no_pad_force_shows_the_undeformed_gel(world):
    """The shortcut for an unpressed gel gives what rendering would (same frame noise)."""
    world.reset("cup")
    world.move_to([0.0, 0.0, 0.05, 0.0])
    cfg, gel = world.config.gelsight_left, world._gelsight["left"]
    rng = world._frame_rng("gelsight_left")
    rendered = gel.render(world.tactile_depth("left"), 0.0, 0.0, rng, world.gel)
    np.testing.assert_array_equal(world.tactile_image("left"), rendered)
    assert cfg.height_px == rendered.shape[0]


def test_background_is_the_pre_contact_frame(world):
    world.reset("cup")
    world.move_to([0.0, 0.0, 0.05, 0.0])
    before = world.tactile_image("left")
    world.close(12.0)
    np.testing.assert_array_equal(world.tactile_background("left"), before)
    assert np.abs(world.tactile_image("left").astype(int) - before).mean() > 1.0


def test_point_cloud_locates_the_object(world):
    world.reset("tall_box", (0.05, -0.03, 0.3))
    pts = world.object_point_cloud()
    assert len(pts) > 50
    assert np.median(pts[:, 0]) == pytest.approx(0.05, abs=0.02)  # front face is seen: biased
    assert np.median(pts[:, 1]) == pytest.approx(-0.03, abs=0.01)
    assert np.percentile(pts[:, 2], 99.7) == pytest.approx(0.12, abs=0.006)
    assert pts[:, 2].min() > 0.0  # table removed


def test_invalid_commands_raise_and_change_nothing(world):
    world.reset("cup")
    world.move_to([0.0, 0.0, 0.05, 0.0])
    before = world.get_state()
    bad_calls = [
        lambda: world.close(3.0),
        lambda: world.close(25.5),
        lambda: world.close(float("nan")),
        lambda: world.move_to([0.0, 0.0, float("nan"), 0.0]),
        lambda: world.move_to([0.5, 0.0, 0.05, 0.0]),
        lambda: world.move_to([0.0, 0.0, 0.005, 0.0]),
        lambda: world.move_to([0.0, 0.0, 0.05]),
        lambda: world.move_relative(0.0, 0.0, 1.0, 0.0),
        lambda: world.move_relative(0.0, float("inf"), 0.0, 0.0),
    ]
    for call in bad_calls:
        with pytest.raises(ValueError):
            call()
    after = world.get_state()
    np.testing.assert_array_equal(before["physics"], after["physics"])
    with pytest.raises(ValueError, match=r"within \[4.0, 25.0\] N"):
        world.close(30)
    with pytest.raises(KeyError, match="no object named 'missing'"):
        world.reset("missing")


def _episode(world, seed):
    rng = np.random.default_rng(seed)
    world.reset("cup", (rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-3, 3)))
    p = world.object_position()
    world.move_to([p[0] + rng.uniform(-0.01, 0.01), p[1], 0.04, rng.uniform(-1, 1)])
    world.close(rng.uniform(4, 25))
    obs = world.observe()
    world.open()
    world.move_relative(0.0, 0.0, 0.01, 0.1)
    world.close(8.0)
    return obs, world.lift_and_hold(), world.get_state()["physics"]


def test_same_seed_same_trajectory(world):
    obs_a, held_a, phys_a = _episode(world, 3)
    obs_b, held_b, phys_b = _episode(world, 3)
    assert held_a == held_b
    np.testing.assert_array_equal(phys_a, phys_b)
    for key in obs_a:
        np.testing.assert_array_equal(obs_a[key], obs_b[key], err_msg=key)
    _, _, phys_c = _episode(world, 4)
    assert not np.array_equal(phys_a, phys_c)


def test_get_state_reset_to_replays_exactly(world):
    world.reset("cup", (0.01, 0.0, 0.2))
    world.move_to([0.01, 0.0, 0.05, 0.3])
    world.close(9.0)
    state = world.get_state()
    held = world.lift_and_hold()
    end = world.get_state()["physics"]
    world.reset("ball")  # elsewhere entirely, another model
    world.reset_to(state)
    np.testing.assert_array_equal(world.tactile_background("left"), state["background_left"])
    assert world.lift_and_hold() == held
    np.testing.assert_array_equal(world.get_state()["physics"], end)


def test_reset_places_the_object_upright_and_can_place_the_gripper(world):
    world.reset("tall_box", (0.05, 0.02, 0.7), gripper_pose=(0.05, 0.02, 0.1, 0.7))
    assert world.object_tilt_rad() < 0.02 and world.object_in_workspace()
    np.testing.assert_allclose(world.object_position(), [0.05, 0.02, 0.06], atol=1e-3)
    np.testing.assert_allclose(world.pose(), [0.05, 0.02, 0.1, 0.7], atol=2e-3)
    with pytest.raises(ValueError, match="outside the workspace"):
        world.reset("tall_box", (0.5, 0.0, 0.0))


def test_frame_hook_fires_on_simulated_time_and_changes_nothing(world):
    _, held_a, phys_a = _episode(world, 5)
    times = []
    world.frame_interval_s = 0.25
    world.frame_hook = lambda w: times.append(w.time_s)
    try:
        _, held_b, phys_b = _episode(world, 5)
    finally:
        world.frame_hook = None
    assert held_a == held_b
    np.testing.assert_array_equal(phys_a, phys_b)  # recording does not touch the physics
    steps = np.diff(times)
    assert len(times) > 10 and np.allclose(steps, 0.25, atol=world.model.opt.timestep * 1.01)
    assert times[-1] >= world.time_s - 0.25


def test_renderers_shared_across_placements_render_as_new_ones():
    """Placing another primitive object keeps the render contexts (same visual assets); the
    frames equal those of freshly built renderers, and a mesh object (the rock) gets its own."""
    from regrasp.sim.objects import load_object_set
    from regrasp.sim.world import World

    hard = load_object_set("hard")
    assert hard.get("rock").shape == "mesh"
    shared, fresh = World(hard), World(hard)
    try:
        shared.reset("small_die")
        first = (shared._renderer, shared._tactile_renderer)
        for w in (shared, fresh):
            w.reset("stress_ball", (0.02, -0.01, 0.3))
            w.move_to([0.02, -0.01, 0.025, 0.3])
            w.close(8.0)
        assert (shared._renderer, shared._tactile_renderer) == first
        for name in ("front_rgb", "front_depth"):
            np.testing.assert_array_equal(getattr(shared, name)(), getattr(fresh, name)())
        for side in ("left", "right"):
            np.testing.assert_array_equal(shared.tactile_image(side), fresh.tactile_image(side))
        shared.reset("rock")
        assert shared._tactile_renderer is not first[1] and shared._renderer is not first[0]
        assert shared.front_rgb().std() > 0
    finally:
        shared.close_renderer()
        fresh.close_renderer()


def test_an_observation_without_depth_is_the_same_observation_less_the_depth(world):
    """The collection skips the front depth render it never stores; every other image is
    unchanged (each image's noise has its own stream)."""
    from regrasp import fields as F

    world.reset("cup", (0.0, 0.0, 0.0))
    world.close(10.0)
    full, lean = world.observe(), world.observe(depth=False)
    assert F.DEPTH in full and F.DEPTH not in lean
    assert set(full) - {F.DEPTH} == set(lean)
    for key, value in lean.items():
        np.testing.assert_array_equal(value, full[key], err_msg=key)


def test_a_half_turn_of_the_gripper_exchanges_its_gelsights(world):
    """Turned half a turn about its centre, the gripper is itself with the fingers exchanged
    (regrasp.model.symmetry): a marble grasped off-centre prints on the left GelSight what it
    printed on the right, the pads press alike and the front camera sees the same scene."""

    def grasp_at(yaw):
        world.reset("marble", (0.0, 0.0, 0.0))
        p = world.object_position()
        off = 0.004 * np.array([np.cos(0.3), np.sin(0.3)])  # along the pads, 4 mm
        world.move_to([p[0] + off[0], p[1] + off[1], p[2] + 0.0015, yaw])
        world.close(4.0)
        return world.observe(depth=False), world.grip()

    def change(obs, side):  # the print, pixel noise and the frame's offset averaged away
        d = obs[f"tactile_{side}"].astype(float) - obs[f"tactile_{side}_background"]
        d = ndimage.gaussian_filter(d, (3, 3, 0))
        return d - d.mean(axis=(0, 1))

    here, grip_here = grasp_at(0.3)
    there, grip_there = grasp_at(0.3 + np.pi)
    sides_differ = np.abs(change(here, "left") - change(here, "right")).mean()
    assert sides_differ > 2.0  # off-centre: the two prints are far apart
    for side, other in (("left", "right"), ("right", "left")):
        assert np.abs(change(there, side) - change(here, other)).mean() < 0.1 * sides_differ
    assert grip_there.force_left_n == pytest.approx(grip_here.force_right_n, rel=0.01)
    assert grip_there.force_right_n == pytest.approx(grip_here.force_left_n, rel=0.01)
    assert np.abs(there["rgb"].astype(float) - here["rgb"]).mean() < 0.5
