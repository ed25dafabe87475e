"""Evaluation aggregates, Wilson intervals and the Table 2 text."""

from __future__ import annotations

import pytest

from regrasp.evaluate.episode import Episode
from regrasp.evaluate.table2 import aggregate, markdown, to_csv, wilson_interval


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-3) and hi == pytest.approx(0.7634, abs=1e-3)
    assert wilson_interval(10, 10)[1] == 1.0 and wilson_interval(10, 10)[0] == pytest.approx(
        0.7225, abs=1e-3
    )
    assert wilson_interval(0, 20)[0] == 0.0


def test_aggregate_per_object_and_set_average():
    eps = [
        Episode("a", True, 0, 10.0, False),
        Episode("a", False, 2, 20.0, False),
        Episode("b", True, 1, 6.0, False),
        Episode("b", True, 3, 8.0, True),
        Episode("b", True, 0, 4.0, False),
    ]
    r = aggregate(eps)
    assert r["per_object"]["a"]["successes"] == 1 and r["per_object"]["b"]["trials"] == 3
    assert r["per_object"]["a"]["mean_force_n"] == 10.0  # failures do not count
    assert r["overall"]["successes"] == 4 and r["overall"]["mean_regrasps"] == pytest.approx(1.2)
    assert r["overall"]["set_average"] == pytest.approx((0.5 + 1.0) / 2)
    ov = r["overall"]  # one forced lift (b, held); the failure was a lift of its own
    assert (ov["lifts_chosen"], ov["lifts_chosen_held"]) == (4, 3)
    assert (ov["lifts_forced"], ov["lifts_forced_held"]) == (1, 1)
    assert r["per_object"]["a"]["lifts_forced"] == 0
    text = markdown({"tactile_vision": r}, "easy")
    assert "| Lifts chosen: held | 3 of 4 |" in text and "| Lifts forced: held | 1 of 1 |" in text
    assert "50% (1/2)" in text and "100% (3/3)" in text and "94.0%" in text
    assert to_csv({"x": r}).count("\n") == 1 + 3
