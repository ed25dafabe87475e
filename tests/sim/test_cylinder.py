"""Cylinder fitting against synthetic clouds and the simulator's known object poses."""

from __future__ import annotations

import numpy as np
import pytest

from regrasp.sim.cylinder import CylinderFitError, fit_cylinder

CAMERA = np.array([0.48, 0.0, 0.32])


def synthetic_cloud(rng, centre=(0.03, -0.02), radius=0.03, height=0.1, outliers=4):
    """Table grid plus the camera-facing half of a cylinder, its top, and a few stray pixels
    (0.2% of the points above the table: the 99.7th percentile tolerates that many)."""
    gx, gy = np.meshgrid(np.linspace(-0.25, 0.25, 80), np.linspace(-0.25, 0.25, 80))
    table = np.stack([gx.ravel(), gy.ravel(), rng.normal(0, 0.0005, gx.size)], axis=1)
    to_cam = np.arctan2(CAMERA[1] - centre[1], CAMERA[0] - centre[0])
    theta = rng.uniform(to_cam - np.pi / 2, to_cam + np.pi / 2, 1500)
    z = rng.uniform(0, height, 1500)
    side = np.stack([centre[0] + radius * np.cos(theta), centre[1] + radius * np.sin(theta), z], 1)
    r = radius * np.sqrt(rng.uniform(0, 1, 400))
    a = rng.uniform(0, 2 * np.pi, 400)
    top = np.stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), np.full(400, height)], 1)
    stray = rng.uniform([-0.2, -0.2, 0.0], [0.2, 0.2, 0.3], (outliers, 3))
    keep = table[np.hypot(table[:, 0] - centre[0], table[:, 1] - centre[1]) > radius]
    return np.concatenate([keep, side, top, stray])


def test_fit_recovers_a_synthetic_cylinder_despite_stray_points():
    rng = np.random.default_rng(0)
    cyl = fit_cylinder(synthetic_cloud(rng), rng, CAMERA)
    assert np.hypot(cyl.centre_x_m - 0.03, cyl.centre_y_m + 0.02) < 0.004
    assert cyl.radius_m == pytest.approx(0.03, abs=0.004)
    assert cyl.height_m == pytest.approx(0.10, abs=0.003)


def test_plain_median_is_biased_towards_the_camera():
    """Why the view correction exists: the authors' median sees only the near side."""
    rng = np.random.default_rng(1)
    cyl = fit_cylinder(synthetic_cloud(rng), rng, camera_pos_m=None)
    assert cyl.centre_x_m - 0.03 > 0.01  # pulled towards the camera at +x


@pytest.mark.parametrize("name", ["cup", "tall_box", "heavy_slippery"])
def test_fit_matches_the_simulated_object(world, name):
    rng = np.random.default_rng(2)
    for _ in range(3):
        x, y = rng.uniform(-0.1, 0.1, 2)
        world.reset(name, (x, y, rng.uniform(-3, 3)))
        cyl = fit_cylinder(world.scene_point_cloud(), rng, world.front_camera_pose()[0])
        p = world.object_position()
        top = p[2] + world.object.half_extents_m()[2]
        assert np.hypot(cyl.centre_x_m - p[0], cyl.centre_y_m - p[1]) < 0.01
        assert cyl.height_m == pytest.approx(top, abs=0.005)


def test_nothing_on_the_table_is_an_error():
    rng = np.random.default_rng(3)
    gx, gy = np.meshgrid(np.linspace(-0.2, 0.2, 30), np.linspace(-0.2, 0.2, 30))
    table = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    with pytest.raises(CylinderFitError, match="points lie more than 5 mm above the table"):
        fit_cylinder(table, rng, CAMERA)
