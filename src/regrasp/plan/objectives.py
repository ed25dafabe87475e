"""Which candidate to take, given calibrated success probabilities: (N,) of one model, or
(K, N) of an ensemble's K members (the objectives then read their mean, and the pessimistic
and minimum-force ones their spread too)."""

from __future__ import annotations

import numpy as np

from regrasp.errors import ConfigError
from regrasp.sim.config import LIFT_THRESHOLD

OBJECTIVES = ("max_success", "min_force", "pessimistic")


def max_success(p: np.ndarray, candidates: np.ndarray) -> int:
    """The paper's default: argmax_a f(s, a)."""
    return int(np.argmax(p))


def min_force(
    p: np.ndarray, candidates: np.ndarray, threshold: float = LIFT_THRESHOLD, kappa: float = 0.0
) -> int:
    """The least force among candidates with p > threshold, the most likely when none
    qualifies (the paper's minimum-force grasp). For an ensemble's members (K, N) p is
    ``pessimistic_value(p, kappa)``: with kappa > 0 a gentle grasp must be one the members
    agree holds, so that the lowest forces are not picked because one member overrates
    them (kappa 0: their mean)."""
    value = pessimistic_value(p, kappa)
    ok = np.nonzero(value > threshold)[0]
    if ok.size == 0:
        return int(np.argmax(value))
    forces = candidates[ok, 4]
    best = ok[forces == forces.min()]
    return int(best[np.argmax(value[best])])  # among equal forces, the likelier


def pessimistic_value(members: np.ndarray, kappa: float = 1.0) -> np.ndarray:
    """mean - kappa * std over the members' probabilities, per candidate: a candidate the
    members disagree on is worth less than its mean (one model: its probability)."""
    m = np.atleast_2d(members)
    return m.mean(axis=0) - kappa * m.std(axis=0)


def pessimistic(members: np.ndarray, candidates: np.ndarray, kappa: float = 1.0) -> int:
    """argmax of ``pessimistic_value``: the planner cannot pick an action because one model
    happens to overrate it."""
    return int(np.argmax(pessimistic_value(members, kappa)))


def choose(objective: str, p: np.ndarray, candidates: np.ndarray, **kwargs) -> int:
    """The chosen candidate's index; ``p`` (N,) or (K, N) (module docstring)."""
    if objective == "pessimistic":
        return pessimistic(p, candidates, **kwargs)
    if objective == "min_force":
        return min_force(p, candidates, **kwargs)
    p = np.atleast_2d(p).mean(axis=0)
    if objective == "max_success":
        return max_success(p, candidates)
    raise ConfigError("objective", f"must be one of {OBJECTIVES}, got {objective!r}")
