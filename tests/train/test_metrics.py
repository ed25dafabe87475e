"""Metrics and Platt scaling on cases with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from regrasp.train.metrics import (
    expected_calibration_error,
    fit_platt,
    roc_auc,
    sigmoid,
)


def test_roc_auc_known_values():
    y = np.array([0, 0, 1, 1])
    assert roc_auc(np.array([0.1, 0.2, 0.8, 0.9]), y) == 1.0
    assert roc_auc(np.array([0.9, 0.8, 0.2, 0.1]), y) == 0.0
    assert roc_auc(np.array([0.5, 0.5, 0.5, 0.5]), y) == 0.5
    assert roc_auc(np.array([0.1, 0.4, 0.35, 0.8]), y) == 0.75
    assert np.isnan(roc_auc(np.array([0.1, 0.2]), np.array([1, 1])))


def test_ece_of_perfect_and_of_overconfident_predictions():
    rng = np.random.default_rng(0)
    p = rng.uniform(0, 1, 20000)
    y = (rng.uniform(0, 1, p.size) < p).astype(float)
    assert expected_calibration_error(p, y) < 0.02
    assert expected_calibration_error(np.where(p > 0.5, 0.99, 0.01), y) > 0.2


def test_platt_scaling_lowers_the_ece_of_a_miscalibrated_model():
    rng = np.random.default_rng(1)
    true_logit = rng.normal(0.5, 1.5, 5000)
    y = (rng.uniform(size=true_logit.size) < sigmoid(true_logit)).astype(float)
    overconfident = 4.0 * true_logit - 1.0
    before = expected_calibration_error(sigmoid(overconfident), y)
    a, b = fit_platt(overconfident, y)
    after = expected_calibration_error(sigmoid(a * overconfident + b), y)
    assert after < before / 3
    assert a == pytest.approx(0.25, abs=0.05) and b == pytest.approx(0.25, abs=0.15)
