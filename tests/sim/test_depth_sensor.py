"""The front depth camera's Kinect v2 model: noise level, holes by material, flying pixels."""

from __future__ import annotations

import math

import numpy as np
import pytest

from regrasp.sim.camera import Intrinsics
from regrasp.sim.depth_sensor import axial_sigma_m, kinect_depth

FAR = 4.0
INTR = Intrinsics.from_fovy(50.0, 128, 128)
CAM_POS, CAM_MAT = np.array([0.0, 0.0, 2.0]), np.eye(3)  # looking straight down at z = 0


def _sense(depth, alone, material="matte", seed=0):
    return kinect_depth(
        depth, alone, material, INTR, CAM_POS, CAM_MAT, FAR, 5.0, np.random.default_rng(seed)
    )


def test_axial_noise_follows_fankhauser_at_normal_incidence():
    # sigma_z = 1.5 - 0.5 z + 0.3 z^2 mm head-on: 1.3 mm at 1 m, 2.7 mm at 2 m.
    assert axial_sigma_m(np.array(1.0), np.array(0.0)) == pytest.approx(1.3e-3)
    assert axial_sigma_m(np.array(2.0), np.array(0.0)) == pytest.approx(1.7e-3)
    # ... and grows steeply towards grazing incidence.
    assert axial_sigma_m(np.array(1.0), np.array(math.radians(80))) > 5e-3
    table = np.full((128, 128), 2.0, np.float32)  # the table plane, head-on, 2 m away
    noisy = _sense(table, np.full_like(table, FAR))
    centre = (noisy - table)[32:96, 32:96]
    assert centre.std() == pytest.approx(1.7e-3, rel=0.1)
    assert abs(centre.mean()) < 2e-4


def _box_scene():
    """A 20 cm raised square (an object) in the middle of the table, seen from above."""
    table = np.full((128, 128), 2.0, np.float32)
    alone = np.full_like(table, FAR)
    alone[48:80, 48:80] = 1.8
    scene = np.minimum(table, alone)
    return scene, alone


def test_materials_return_or_not():
    scene, alone = _box_scene()
    top = (slice(52, 76), slice(52, 76))
    matte = _sense(scene, alone, "matte")
    assert np.all(np.abs(matte[top] - 1.8) < 0.02)
    # Head-on, a dark top still returns (0.2 of a matte surface's light > the 0.1 threshold).
    assert np.all(matte[top] < FAR) and np.all(_sense(scene, alone, "dark")[top] < FAR)
    # A clear top passes the light: the sensor reads the table behind it (head-on, the
    # Fresnel reflection returns instead: here every top pixel is within 10 degrees).
    clear = _sense(scene, alone, "transparent")
    assert np.all(np.abs(clear[top] - 1.8) < 0.02)


def test_glancing_dark_and_clear_surfaces_return_nothing_or_the_background():
    """A plane tilted 70 degrees from the rays: matte returns, dark (0.2 cos 70 < 0.1) does
    not, transparent reads the table behind."""
    v, u = np.indices((128, 128))
    y_cam = -(v - INTR.cy) / INTR.fy
    # plane through (0, 0, -1.8) in the camera frame with its normal 70 degrees off -z
    tilt = math.radians(70)
    n = np.array([0.0, math.sin(tilt), math.cos(tilt)])
    x_cam = (u - INTR.cx) / INTR.fx
    rays = np.stack([x_cam, y_cam, -np.ones_like(x_cam)], -1)
    t = (n @ np.array([0.0, 0.0, -1.8])) / (rays @ n)
    alone = np.where((t > 0) & (t < 1.95), t, FAR).astype(np.float32)
    scene = np.minimum(alone, 2.0).astype(np.float32)
    region = (alone < FAR) & (np.abs(u - 64) < 20) & (np.abs(v - 64) < 20)
    assert region.sum() > 200
    assert np.mean(_sense(scene, alone, "matte")[region] < FAR) > 0.95
    assert np.mean(_sense(scene, alone, "dark")[region] < FAR) < 0.05
    clear = _sense(scene, alone, "transparent")[region]
    assert np.mean(np.abs(clear - 2.0) < 0.02) > 0.9


def test_flying_pixels_between_object_and_table():
    scene, alone = _box_scene()
    noisy = _sense(scene, alone)
    edge = np.zeros_like(scene, bool)
    edge[47:49, 48:80] = edge[79:81, 48:80] = True
    between = (noisy[edge] > 1.82) & (noisy[edge] < 1.98)
    assert between.mean() > 0.5
    interior = noisy[55:73, 55:73]
    assert np.all(np.abs(interior - 1.8) < 0.02)


def test_world_depth_is_a_function_of_its_state(world):
    world.reset("cup", (0.02, -0.01, 0.3))
    state = world.get_state()
    first = world.front_depth()
    exact = world.front_depth(exact=True)
    assert np.abs(first - exact)[exact < 1.0].std() > 5e-4  # millimetres of noise
    world.reset_to(state)
    # A replay sees the same frame: the same noise (the GL render itself may differ in the
    # last float32 bit after a restore).
    assert np.abs(world.front_depth() - first).max() < 1e-5
    world._step_for(0.01)
    assert np.abs(world.front_depth() - first)[exact < 1.0].std() > 5e-4  # a new frame
