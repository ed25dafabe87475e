"""Softness as a physical stiffness (regrasp.sim.compliance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from regrasp.sim.compliance import (
    MIN_TIMECONST_S,
    POISSON,
    contact_timeconst_s,
    gel_series_factor,
    hertz_stiffness_n_m,
    softness_of,
    young_modulus_pa,
)
from regrasp.sim.config import GelSightConfig
from regrasp.sim.gelsight import contact_mask
from regrasp.sim.objects import load_object_set
from regrasp.sim.scene import GEL_CAMERA_BACKOFF_M


def test_softness_is_the_modulus_on_a_log_scale():
    assert young_modulus_pa(0.0) == pytest.approx(2e9)
    assert young_modulus_pa(1.0) == pytest.approx(1e4)
    assert young_modulus_pa(0.5) == pytest.approx(math.sqrt(2e9 * 1e4))
    for e in (1.3e4, 3e5, 4.5e5, 2.3e6):
        assert young_modulus_pa(softness_of(e)) == pytest.approx(e, rel=0.01)
    assert softness_of(7e10) == 0.0 and softness_of(10.0) == 1.0  # glass, clipped


def test_hertz_stiffness_is_the_slope_of_the_load_depth_curve():
    e, r = 3e5, 0.02
    e_star = e / (1 - POISSON**2)

    def depth(f):  # F = 4/3 E* sqrt(R) d^(3/2)
        return (3 * f / (4 * e_star * math.sqrt(r))) ** (2 / 3)

    slope = 0.02 / (depth(10.01) - depth(9.99))
    assert hertz_stiffness_n_m(e, r, 10.0) == pytest.approx(slope, rel=1e-4)


def test_only_the_softest_objects_ring_slower_than_the_integrator_floor():
    # a 120 g stuffed animal of 3.5 cm: k = 668 N/m at 10 N, sqrt(m / k) = 13.4 ms
    assert contact_timeconst_s(1.0, 0.12, 0.035) == pytest.approx(0.0134, abs=3e-4)
    assert contact_timeconst_s(0.0, 0.5, 0.03) == MIN_TIMECONST_S  # plastic
    assert contact_timeconst_s(softness_of(4.5e5), 0.03, 0.02) == MIN_TIMECONST_S  # dry sponge
    taus = [contact_timeconst_s(s, 0.1, 0.03) for s in np.linspace(0, 1, 11)]
    assert all(b >= a for a, b in zip(taus, taus[1:], strict=False))
    soft = {
        o.name
        for s in ("easy", "hard")
        for o in load_object_set(s).objects
        if contact_timeconst_s(o.softness, o.mass_kg, float(o.half_extents_m().min()))
        > MIN_TIMECONST_S
    }
    assert soft == {"plush_toy", "stress_ball"}


def test_a_softer_object_prints_a_larger_patch_at_the_same_force():
    cfg = GelSightConfig()
    gel = cfg.gel_modulus_pa()
    assert gel == pytest.approx(0.143e6, rel=0.01)
    assert gel_series_factor(0.0, gel) > 0.9999
    assert gel_series_factor(1.0, gel) == pytest.approx(1e4 / (1e4 + gel))
    v, u = np.indices((cfg.height_px, cfg.width_px), dtype=float)
    px_mm = 18.88 / cfg.width_px
    r2 = ((u - 79.5) ** 2 + (v - 59.5) ** 2) * px_mm**2
    sag_mm = np.where(r2 < 400, 20 - np.sqrt(np.maximum(400 - r2, 0)), 50)  # a 2 cm sphere
    depth = (GEL_CAMERA_BACKOFF_M + sag_mm / 1000).astype(np.float32)
    areas = [contact_mask(cfg, depth, 10.0, s).mean() for s in (0.0, 0.66, 1.0)]
    assert areas[0] < areas[1] < areas[2]
