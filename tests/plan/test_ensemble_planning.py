"""The planner with an ensemble's members: the pessimistic objective, the members' mean and
spread at the chosen action, and CEM's trust region around the current grasp."""

from __future__ import annotations

import numpy as np
import pytest

from regrasp.plan.actions import paper_ranges
from regrasp.plan.objectives import choose
from regrasp.plan.search import CEMSearch, RandomSearch


def test_the_pessimistic_objective_prefers_what_the_members_agree_on():
    cands = np.zeros((3, 5))
    members = np.array([[0.99, 0.76, 0.5], [0.61, 0.74, 0.5]])  # 0: mean 0.80, disputed
    assert choose("max_success", members, cands) == 0
    assert choose("pessimistic", members, cands, kappa=1.0) == 1  # 0.75 - 0.01 > 0.80 - 0.19
    assert choose("pessimistic", members, cands, kappa=0.0) == choose("max_success", members, cands)
    one = np.array([0.2, 0.9, 0.5])
    assert choose("pessimistic", one, cands) == 1  # one model: its probabilities


def test_random_search_reports_the_members_mean_and_spread():
    def score(c):
        return np.stack([np.full(len(c), 0.6), np.full(len(c), 0.8)])

    d = RandomSearch(n_random=20, n_force_sweep=0, objective="pessimistic").plan(
        score, np.random.default_rng(0)
    )
    assert d.probability == pytest.approx(0.7) and d.spread == pytest.approx(0.1)


def test_cem_trust_region_starts_at_the_current_grasp():
    ranges = paper_ranges()
    seen = []

    def score(c):
        seen.append(c.copy())
        return -np.abs(c[:, 4] - 20.0)  # prefers 20 N

    current = np.array([0.0, 0.0, 0.0, 0.0, 8.0])
    d = CEMSearch(ranges=ranges, trust_region=0.1).plan(score, np.random.default_rng(0), current)
    first = seen[0]
    half = (ranges.high - ranges.low) / 2
    assert np.allclose(first.mean(0), current, atol=0.3 * half)
    assert np.all(first.std(0) <= 0.15 * half)
    wide = []
    CEMSearch(ranges=ranges).plan(
        lambda c: wide.append(c) or -np.abs(c[:, 4] - 20.0), np.random.default_rng(0), current
    )
    assert wide[0][:, 4].std() > 3 * first[:, 4].std()
    assert d.evaluations == 4 * 500
    with pytest.raises(ValueError, match="trust_region must be within"):
        CEMSearch(trust_region=2.0)
    with pytest.raises(ValueError, match="objective of the CEM search"):
        CEMSearch(objective="min_force")
