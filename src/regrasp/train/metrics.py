"""Predictor metrics: accuracy, ROC-AUC, expected calibration error, Platt scaling."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def sigmoid(x: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-np.clip(x, -60, 60)))


def platt_scaled(logits: np.ndarray, platt) -> np.ndarray:
    """Calibrated probabilities sigmoid(a * logits + b) for Platt's ``platt`` = (a, b) (a
    pair, or a model's ``platt`` buffer)."""
    a, b = (float(v) for v in platt)
    return sigmoid(a * logits + b)


def accuracy(probs: np.ndarray, labels: np.ndarray) -> float:
    return float(np.mean((probs > 0.5) == (labels > 0.5)))


def roc_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (Mann-Whitney U, ties counted half); NaN with one class."""
    labels = labels > 0.5
    n_pos, n_neg = int(labels.sum()), int((~labels).sum())
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores))
    sorted_scores = scores[order]
    i = 0
    while i < len(scores):  # average ranks over ties
        j = i
        while j + 1 < len(scores) and sorted_scores[j + 1] == sorted_scores[i]:
            j += 1
        ranks[order[i : j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return float((ranks[labels].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def expected_calibration_error(probs: np.ndarray, labels: np.ndarray, bins: int = 15) -> float:
    """Sum over equal-width confidence bins of |accuracy - mean probability| x bin share."""
    edges = np.linspace(0.0, 1.0, bins + 1)
    idx = np.clip(np.digitize(probs, edges[1:-1]), 0, bins - 1)
    total = 0.0
    for b in range(bins):
        mask = idx == b
        if mask.any():
            total += mask.mean() * abs(labels[mask].mean() - probs[mask].mean())
    return float(total)


def fit_platt(logits: np.ndarray, labels: np.ndarray, iterations: int = 100) -> tuple[float, float]:
    """Platt's (a, b) for p = sigmoid(a * logit + b), minimising the log loss against Platt's
    smoothed targets (N+ + 1) / (N+ + 2), 1 / (N- + 2) with a >= 0: the scaling may flatten the
    model (a = 0, the base rate, for logits that carry no information) but never invert it.

    Damped Newton on logits scaled into [-1, 1]: a step is taken only when it lowers the loss
    (halved until it does, else the fit stops), so separable, constant or extreme logits (all
    +-1e6, say) cannot throw it off; a step that would make a negative is cut at a = 0."""
    y = np.asarray(labels) > 0.5
    n_pos, n_neg = int(y.sum()), int((~y).sum())
    t = np.where(y, (n_pos + 1) / (n_pos + 2), 1 / (n_neg + 2))
    x = np.asarray(logits, dtype=np.float64)
    if x.size == 0:
        raise ValueError("fit_platt needs at least one example")
    scale = max(float(np.max(np.abs(x))), 1.0)  # large logits only: never divide by ~0
    x = x / scale

    def loss(a: float, b: float) -> float:
        z = a * x + b  # log(1 + e^z) - t z, computed stably
        return float(np.sum(np.logaddexp(0.0, z) - t * z))

    a, b = 0.0, 0.0
    current = loss(a, b)
    for _ in range(iterations):
        p = sigmoid(a * x + b)
        g = np.array([np.sum((p - t) * x), np.sum(p - t)])
        w = p * (1 - p)
        h = np.array([[np.sum(w * x * x), np.sum(w * x)], [np.sum(w * x), np.sum(w)]])
        step = np.linalg.solve(h + 1e-9 * (np.trace(h) + 1e-12) * np.eye(2), g)
        if step[0] > a:  # the step would make a negative: stop a at 0
            if a > 0.0:
                step *= a / step[0]
            else:  # already at 0: move b alone
                step[0] = 0.0
        accepted = False
        for _halving in range(60):
            trial = loss(a - step[0], b - step[1])
            if trial < current:
                accepted = True
                break
            step = step / 2
        if not accepted:
            break
        a, b = max(0.0, a - step[0]), b - step[1]
        done = current - trial < 1e-12 * max(1.0, abs(current))
        current = trial
        if done:
            break
    return float(a / scale), float(b)


def reliability_diagram(
    labels: np.ndarray, before: np.ndarray, after: np.ndarray, path: Path, bins: int = 10
) -> None:
    """PNG: observed success rate against predicted probability, before and after Platt."""
    from regrasp import fileio

    plt = fileio.pyplot()
    fig, ax = plt.subplots(figsize=(4.5, 4.5), dpi=110)
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--", label="perfect")
    edges = np.linspace(0, 1, bins + 1)
    for probs, name in ((before, "raw"), (after, "Platt-scaled")):
        idx = np.clip(np.digitize(probs, edges[1:-1]), 0, bins - 1)
        xs = [probs[idx == i].mean() for i in range(bins) if (idx == i).any()]
        ys = [labels[idx == i].mean() for i in range(bins) if (idx == i).any()]
        ece = expected_calibration_error(probs, labels)
        ax.plot(xs, ys, marker="o", label=f"{name} (ECE {ece:.3f})")
    ax.set(
        xlabel="predicted success probability",
        ylabel="observed success rate",
        xlim=(0, 1),
        ylim=(0, 1),
        title="Reliability on held-out examples",
    )
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fileio.save_figure(fig, path)
    plt.close(fig)
