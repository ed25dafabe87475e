"""Planner: ranges, the action vector, objectives, fast == naive scoring, search quality."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from regrasp.model.config import model_config
from regrasp.model.network import VisuoTactileNet
from regrasp.plan.actions import (
    ActionRanges,
    action_vectors,
    paper_ranges,
    sample_candidates,
    start_support_bounds,
)
from regrasp.plan.bench import synthetic_state
from regrasp.plan.objectives import choose, max_success, min_force
from regrasp.plan.scoring import FastScorer, naive_probabilities
from regrasp.plan.search import CEMSearch, RandomSearch
from regrasp.sim.episode import gripper_frame_motion


def test_candidates_respect_the_ranges_and_include_the_force_sweep():
    c = sample_candidates(np.random.default_rng(0))
    assert c.shape == (5000, 5)
    assert np.all(np.abs(c[:, :3]) <= 0.02) and np.all(np.abs(c[:, 3]) <= math.radians(17))
    assert np.all((c[:, 4] >= 4) & (c[:, 4] <= 25))
    sweep = c[4900:]
    assert np.all(sweep[:, :4] == 0) and sweep[0, 4] == 4 and sweep[-1, 4] == 25
    narrow = sample_candidates(np.random.default_rng(0), 100, 0, ActionRanges(0.01, 5.0, (8, 9)))
    assert np.all(np.abs(narrow[:, :3]) <= 0.01) and np.all(narrow[:, 4] >= 8)


def test_action_vectors_match_the_datasets_layout():
    c = np.array([[0.01, -0.005, 0.002, 0.1, 12.0]])
    pose = np.array([0.05, 0.0, 0.04, 0.7])
    v = action_vectors(c, pose, force_now_n=10.0)[0]
    np.testing.assert_allclose(v[:5], [0.01, -0.005, 0.002, 0.1, 2.0], rtol=1e-6)
    np.testing.assert_allclose(v[5:9], pose, rtol=1e-6)
    np.testing.assert_allclose(v[9:12], gripper_frame_motion([0.01, -0.005, 0.002], 0.7), rtol=1e-5)
    assert v[12] == 12.0  # the commanded force, for a model with use_target_force


def test_min_force_takes_the_gentlest_confident_candidate_or_falls_back():
    cands = np.zeros((5, 5))
    cands[:, 4] = [20, 6, 10, 4, 15]
    p = np.array([0.99, 0.93, 0.95, 0.5, 0.91])
    assert min_force(p, cands, 0.9) == 1  # 6 N is the least force with p > 0.9
    assert max_success(p, cands) == 0
    low = np.array([0.3, 0.8, 0.2, 0.1, 0.4])
    assert min_force(low, cands, 0.9) == 1  # nobody qualifies: the most likely
    with pytest.raises(ValueError, match="objective must be one of"):
        choose("fastest", p, cands)


def test_an_ensembles_gentlest_grasp_is_one_its_members_agree_on():
    cands = np.zeros((3, 5))
    cands[:, 4] = [5, 8, 20]
    members = np.array(
        [
            [1.00, 0.93, 0.97],  # 5 N: mean 0.92, two members say 1.0 and
            [1.00, 0.94, 0.98],  # one says 0.76; 8 N: mean 0.93, all agree
            [0.76, 0.92, 0.99],
        ]
    )
    assert choose("min_force", members, cands, threshold=0.9, kappa=0.0) == 0  # the mean's
    assert choose("min_force", members, cands, threshold=0.9, kappa=1.0) == 1

    def score(c):  # below 6 N the two members disagree (mean 0.92), above it both say 0.95
        return np.stack([np.where(c[:, 4] < 6, m, 0.95) for m in (1.0, 0.84)])

    for kappa, force_n in ((0.0, 4.0), (1.0, 14.5)):  # the sweep's 4, 14.5 and 25 N
        search = RandomSearch(n_random=0, n_force_sweep=3, objective="min_force", kappa=kappa)
        assert search.plan(score, np.random.default_rng(0)).action[4] == force_n
    nobody = np.array([[0.8, 0.99, 0.1], [0.8, 0.99, 0.1], [0.8, 0.5, 0.1]])
    assert choose("min_force", nobody, cands, threshold=0.9, kappa=0.0) == 1  # best mean
    assert choose("min_force", nobody, cands, threshold=0.9, kappa=1.0) == 0  # agreed on


def test_fast_scorer_equals_the_naive_one():
    torch.manual_seed(0)
    model = VisuoTactileNet(model_config("tiny", "tactile_vision")).eval()
    model.platt.copy_(torch.tensor([1.3, -0.2]))
    cands = sample_candidates(np.random.default_rng(1), 300, 20)
    vectors = action_vectors(cands, np.array([0.0, 0.0, 0.05, 0.3]), 10.0)
    state = synthetic_state()
    fast = FastScorer(model, chunk=128).probabilities(state, vectors)
    naive = naive_probabilities(model, state, vectors)
    np.testing.assert_allclose(fast, naive, rtol=1e-5, atol=1e-6)
    assert fast.std() > 0  # the actions matter to this model


@pytest.mark.parametrize("preset", ["tiny", "cpu"])
def test_bf16_scoring_chooses_what_float32_would(preset):
    """The planner's choice under bfloat16: its float32 probability within 0.005 of the float32
    best of the paper's 5,000 candidates; the probabilities come back float32, Platt applied."""
    torch.manual_seed(0)
    model = VisuoTactileNet(model_config(preset, "tactile_vision")).eval()
    model.platt.copy_(torch.tensor([20.0, -0.5]))  # spread the probabilities out
    cands = sample_candidates(np.random.default_rng(2))
    vectors = action_vectors(cands, np.array([0.02, -0.01, 0.05, 0.3]), 10.0)
    state = synthetic_state(3)
    p32 = FastScorer(model).probabilities(state, vectors)
    bf16 = FastScorer(model, precision="bf16")
    p16 = bf16.probabilities(state, vectors)
    assert p32.max() - p32.min() > 0.1  # a choice that can go wrong
    assert p16.dtype == np.float32 and bf16.model.platt.dtype == torch.float32
    assert p32[np.argmax(p16)] >= p32.max() - 0.005
    np.testing.assert_allclose(p16, p32, atol=0.05)
    assert next(bf16.compute[0].parameters()).dtype == torch.bfloat16
    assert next(model.parameters()).dtype == torch.float32  # the model itself is untouched
    with pytest.raises(ValueError, match="precision must be one of"):
        FastScorer(model, precision="fp16")


def _peaked(cands: np.ndarray) -> np.ndarray:
    """A known score: best at dx=1 cm, dz=-2 cm, 9 N."""
    target = np.array([0.01, 0.0, -0.02, 0.0, 9.0])
    scale = np.array([0.01, 0.01, 0.01, 0.3, 5.0])
    return np.exp(-0.5 * (((cands - target) / scale) ** 2).sum(axis=1))


def test_random_search_and_cem_find_a_known_optimum():
    rs = RandomSearch().plan(_peaked, np.random.default_rng(0))
    cem = CEMSearch(iterations=4, population=250).plan(_peaked, np.random.default_rng(0))
    assert rs.evaluations == 5000 and cem.evaluations == 1000
    assert rs.probability > 0.8 and cem.probability >= rs.probability - 0.05
    error = np.abs(cem.action - np.array([0.01, 0.0, -0.02, 0.0, 9.0]))
    assert np.all(error <= [0.004, 0.004, 0.004, 0.2, 2.0]), error
    assert np.all(cem.action >= paper_ranges().low) and np.all(cem.action <= paper_ranges().high)


def test_min_force_search_on_the_model_picks_less_force():
    def score(c):  # holds with >= 8 N, better with more
        return np.clip(0.6 + 0.02 * (c[:, 4] - 8), 0, 1) * (c[:, 4] >= 8) + 0.01

    rng = np.random.default_rng(3)
    gentle = RandomSearch(objective="min_force", threshold=0.9).plan(score, rng)
    strong = RandomSearch().plan(score, np.random.default_rng(3))
    assert gentle.probability > 0.9 and gentle.action[4] < strong.action[4]
    assert gentle.action[4] == pytest.approx(23.0, abs=0.5)  # 0.6 + 0.02 * 15 = 0.9


def test_start_support_keeps_the_result_within_one_regrasp_of_the_start():
    r = paper_ranges()
    low, high = start_support_bounds(r, np.zeros(4))
    assert np.allclose(low, r.low) and np.allclose(high, r.high)  # at the start: the range
    # 1.5 cm to +x and 2 cm down already: only 0.5 cm more +x, no more down; a turn of
    # 2 pi + 0.342 rad is 0.342 rad (beyond 17 degrees): no more positive turn
    moved = np.array([0.015, 0.0, -0.02, 2 * np.pi + 0.342])
    low, high = start_support_bounds(r, moved)
    assert high[0] == pytest.approx(0.005) and low[0] == pytest.approx(-0.02)
    assert low[2] == pytest.approx(0.0) and high[2] == pytest.approx(0.02)
    assert high[3] == pytest.approx(0.0) and low[3] == pytest.approx(-r.max_rotation_rad)
    assert (low[4], high[4]) == r.force_range_n
    for rng_seed in range(3):
        c = sample_candidates(np.random.default_rng(rng_seed), 500, 10, r, (low, high))
        after = moved[:3] + c[:, :3]
        assert np.all(np.abs(after[:, [0, 2]]) <= 0.02 + 1e-12)
        assert np.all(c[:, 3] <= 0.0) and np.all(c[500:, :4] == 0)
    # already 3 cm down (outside): it may come back up, not go further down
    low, high = start_support_bounds(r, np.array([0.0, 0.0, -0.03, 0.0]))
    assert (low[2], high[2]) == (0.0, pytest.approx(0.02))
    cem = CEMSearch(iterations=2, population=100).plan(
        _peaked, np.random.default_rng(0), bounds=(low, high)
    )
    assert np.all(cem.action >= low) and np.all(cem.action <= high)
