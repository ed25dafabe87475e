"""The half-turn canonicalisation: the action vectors' arithmetic, and a half_turn model
scoring a state and its half-turned twin alike."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from regrasp import fields as F
from regrasp.model.config import model_config
from regrasp.model.network import VisuoTactileNet
from regrasp.model.symmetry import (
    canonical_action_vectors,
    exchanged_sides,
    half_turned_state,
    half_turns,
)
from regrasp.plan.actions import action_vectors
from regrasp.plan.scoring import FastScorer


def test_half_turns_and_the_canonical_range():
    turns = [0.3, 0.3 + math.pi, 0.3 - math.pi, 0.3 + 2 * math.pi, -math.pi / 2]
    yaw = torch.tensor(turns, dtype=torch.float64)
    assert half_turns(yaw).tolist() == [0, 1, -1, 2, 0]
    top = torch.tensor([math.pi / 2], dtype=torch.float64)
    assert half_turns(top).tolist() == [1]  # [-pi/2, pi/2): open above
    pose = torch.zeros(5, 4, dtype=torch.float64)
    pose[:, 3] = yaw
    assert exchanged_sides(pose).tolist() == [False, True, True, False, False]


def test_canonical_vectors_wrap_the_yaw_and_turn_the_gripper_frame():
    pose = np.array([0.01, -0.02, 0.1, 0.3])
    motion = np.array([[0.01, -0.005, 0.002, 0.2, 12.0]])
    here = torch.from_numpy(action_vectors(motion, pose, 10.0))
    turned = pose + [0, 0, 0, math.pi]
    there = torch.from_numpy(action_vectors(motion, turned, 10.0))
    assert not torch.allclose(here, there)  # the raw vectors differ: yaw and gripper frame
    torch.testing.assert_close(canonical_action_vectors(there), here, atol=1e-6, rtol=0)
    torch.testing.assert_close(canonical_action_vectors(here), here)  # in range: unchanged
    full = torch.from_numpy(action_vectors(motion, pose + [0, 0, 0, 2 * math.pi], 10.0))
    torch.testing.assert_close(canonical_action_vectors(full), here, atol=1e-6, rtol=0)


def _state(seed: int, yaw: float) -> dict:
    g = torch.Generator().manual_seed(seed)
    state = {
        k: torch.randint(0, 256, (24, 32, 3), dtype=torch.uint8, generator=g)
        for k in (*F.TACTILE.values(), *F.TACTILE_BACKGROUND.values())
    }
    state[F.RGB] = torch.randint(0, 256, (32, 32, 3), dtype=torch.uint8, generator=g)
    state[F.POSE] = torch.tensor([0.01, -0.02, 0.1, yaw])
    return state


def _scores(net: VisuoTactileNet, state: dict, motions: np.ndarray) -> np.ndarray:
    scorer = FastScorer(net, precision="fp32")
    vectors = action_vectors(motions, state[F.POSE].numpy().astype(float), 10.0)
    return scorer.probabilities(state, vectors)


@pytest.mark.parametrize("yaw", [0.4, -1.2])
def test_a_half_turn_model_scores_a_state_and_its_twin_alike(yaw):
    torch.manual_seed(0)
    net = VisuoTactileNet(replace(model_config("tiny", "tactile_vision"), half_turn=True)).eval()
    low, high = [-0.02] * 3 + [-0.3, 4.0], [0.02] * 3 + [0.3, 25.0]
    motions = np.random.default_rng(0).uniform(low, high, (64, 5))
    state = _state(1, yaw)
    here, there = _scores(net, state, motions), _scores(net, half_turned_state(state), motions)
    np.testing.assert_allclose(there, here, atol=1e-5)
    # The same weights reading the raw pose tell the twins apart; inside the range they agree.
    raw = VisuoTactileNet(model_config("tiny", "tactile_vision")).eval()
    raw.load_state_dict(net.state_dict())
    assert np.abs(_scores(raw, half_turned_state(state), motions) - here).max() > 1e-3
    np.testing.assert_allclose(_scores(raw, state, motions), here, atol=1e-6)


def test_a_half_turn_model_needs_the_pose():
    net = VisuoTactileNet(replace(model_config("tiny", "tactile"), half_turn=True)).eval()
    batch = {k: v[None] for k, v in _state(2, 0.1).items() if k != F.POSE}
    with pytest.raises(Exception, match="pose"):
        net.encode_state(batch)
