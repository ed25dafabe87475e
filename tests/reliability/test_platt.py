"""Platt scaling never inverts the model: the cases that once inverted it, and property tests on
separable, constant and extreme-logit data.

"Calibrated accuracy on the fitting data never below the raw accuracy" does not hold for
Platt's method itself, even on separable data: with logits [0, 1, 7] and labels [0, 1, 1]
the smoothed targets (1/3 for the negative, 3/4 for the positives) put the optimum's boundary
beyond the positive at 1 (hypothesis found it). What holds and is tested: a >= 0 always, a > 0
when the logits separate the labels (the ranking, and so the AUC, is kept), finite results for
extreme logits, and every example right when all labels agree."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from regrasp.train.metrics import accuracy, fit_platt, roc_auc, sigmoid


def calibrated(logits, labels):
    logits, labels = np.asarray(logits, float), np.asarray(labels, float)
    a, b = fit_platt(logits, labels)
    assert np.isfinite(a) and np.isfinite(b) and a >= 0
    return accuracy(sigmoid(logits), labels), accuracy(sigmoid(a * logits + b), labels), a


def test_the_reported_inversions():
    raw, cal, a = calibrated([-30, -25, 25, 30], [0, 0, 1, 1])  # was a = -8.50
    assert raw == cal == 1.0 and a > 0
    raw, cal, a = calibrated([40, 45, 50], [1, 1, 1])  # was a = -27.2: all became failures
    assert raw == cal == 1.0


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(st.lists(finite, min_size=2, max_size=60, unique=True), st.floats(-1e6, 1e6), st.booleans())
def test_separable_data_keeps_its_ranking(logits, threshold, positive_above):
    x = np.array(logits)
    y = (x > threshold) if positive_above else (x <= threshold)
    _, _, a = calibrated(x, y)
    if positive_above and 0 < y.sum() < len(y):  # the logits rank every success higher
        assert a > 0
        assert roc_auc(a * x, y.astype(float)) == 1.0
    if not positive_above and 0 < y.sum() < len(y):  # every success ranked lower: never flip
        assert a == 0.0


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(st.lists(finite, min_size=1, max_size=60), st.booleans())
def test_constant_labels(logits, label):
    raw, cal, _ = calibrated(logits, [float(label)] * len(logits))
    assert cal >= raw and cal == 1.0  # every example gets the one label seen


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(
    st.lists(st.sampled_from([-1e6, -1e3, -50.0, 0.0, 50.0, 1e3, 1e6]), min_size=2, max_size=40),
    st.lists(st.booleans(), min_size=40, max_size=40),
)
def test_extreme_logits_stay_finite_and_never_flip_the_model(logits, labels):
    x = np.array(logits)
    y = np.array(labels[: len(x)], float)
    a, b = fit_platt(x, y)
    assert np.isfinite(a) and np.isfinite(b) and a >= 0
