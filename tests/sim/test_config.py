"""The world's config: one set of regrasp ranges derived from it, and a JSON round trip (the
config travels with datasets and checkpoints)."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from regrasp.sim.config import ActionRanges, RegraspConfig, SimConfig, with_tactile_resolution


def test_action_ranges_follow_the_config():
    cfg = replace(SimConfig(), regrasp=RegraspConfig(max_translation_m=0.01, max_rotation_deg=5.0))
    cfg = replace(cfg, gripper=replace(cfg.gripper, min_force_n=2.0, max_force_n=30.0))
    r = ActionRanges.from_config(cfg)
    np.testing.assert_allclose(r.low, [-0.01, -0.01, -0.01, -math.radians(5.0), 2.0])
    np.testing.assert_allclose(r.high, [0.01, 0.01, 0.01, math.radians(5.0), 30.0])
    assert r.clip_force(31.0) == 30.0 and r.clip_force(1.0) == 2.0 and r.clip_force(7.5) == 7.5
    assert cfg.action_ranges() == r != SimConfig().action_ranges()


def test_json_round_trip_is_exact():
    cfg = with_tactile_resolution(SimConfig(), 240, 320)
    cfg = replace(cfg, regrasp=replace(cfg.regrasp, placement_tries=3), timestep_s=0.001)
    back = SimConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back == cfg and isinstance(back.camera.pos_m, tuple)
    with pytest.raises(ValueError, match="unknown field"):
        SimConfig.from_dict({**cfg.to_dict(), "gravity": 9.81})


def test_bad_regrasp_ranges_are_refused():
    with pytest.raises(ValueError, match="regrasp"):
        replace(SimConfig(), regrasp=RegraspConfig(max_translation_m=0.0)).validate()
