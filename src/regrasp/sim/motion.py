"""Set-point trajectories of the arm's motions (fractions of the way, one per 100 Hz tick)."""

from __future__ import annotations

import math

import numpy as np


def min_jerk(s: np.ndarray) -> np.ndarray:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def trapezoid_fractions(distance: float, speed: float, accel: float, dt_s: float) -> np.ndarray:
    """Fractions of ``distance`` covered at each tick of a trapezoidal velocity profile that
    accelerates at ``accel`` up to ``speed``, cruises and decelerates (triangular when short),
    as an arm's Cartesian motion planner moves; the last fraction is exactly 1."""
    if distance <= 0:
        return np.ones(1)
    t_acc = min(speed / accel, math.sqrt(distance / accel))
    v = accel * t_acc
    t_cruise = (distance - v * t_acc) / v
    total = 2 * t_acc + t_cruise
    t = np.arange(1, int(math.ceil(total / dt_s)) + 1) * dt_s
    t = np.minimum(t, total)
    up = 0.5 * accel * np.minimum(t, t_acc) ** 2
    cruise = v * np.clip(t - t_acc, 0.0, t_cruise)
    down_t = np.clip(t - t_acc - t_cruise, 0.0, t_acc)
    down = v * down_t - 0.5 * accel * down_t**2
    out = (up + cruise + down) / distance
    out[-1] = 1.0
    return out
