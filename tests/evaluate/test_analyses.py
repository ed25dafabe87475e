"""The analyses' building blocks: sweeps score the right action vectors, histograms count
the executed regrasps of successful grasps, the move-down figure needs a no_pose model."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from regrasp.evaluate.analyses import (
    _sweep,
    action_histograms,
    force_candidates,
    height_candidates,
    move_down,
)
from regrasp.plan.scoring import FastScorer, naive_probabilities

TEST_OBJECTS = str(Path(__file__).parents[1] / "fixtures" / "test_objects.yaml")


def test_sweeps_change_only_their_axis_relative_to_the_state(tiny_model, small_dataset):
    from regrasp.data.dataset import GraspDataset
    from regrasp.model.checkpoint import load_checkpoint, model_from_checkpoint

    f = force_candidates(np.array([4.0, 10.0, 25.0]))
    assert np.all(f[:, :4] == 0) and f[:, 4].tolist() == [4.0, 10.0, 25.0]
    h = height_candidates(np.array([-0.02, 0.0, 0.02]), 7.5)
    assert np.all(h[:, [0, 1, 3]] == 0) and np.all(h[:, 4] == 7.5) and h[0, 2] == -0.02
    model = model_from_checkpoint(load_checkpoint(tiny_model))
    item = GraspDataset(small_dataset, kinds=("grasp",))[0]
    got = _sweep(FastScorer(model), item, f)
    # the reference: the whole network on hand-built vectors: force change from the
    # state's force, its pose, no motion in either frame
    pose = item["pose"].numpy().astype(np.float64)
    vec = np.zeros((3, 13), np.float32)
    vec[:, 4] = f[:, 4] - float(item["force_before"])
    vec[:, 5:9] = pose
    vec[:, 12] = f[:, 4]
    want = naive_probabilities(model, item, vec)
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)


def test_action_histograms_count_successful_regrasps(tmp_path):
    def ep(success, dzs):
        return {
            "success": success,
            "actions": [
                {"dx_m": 0.0, "dy_m": 0.01, "dz_m": dz, "dyaw_rad": 0.1, "force_n": 12.0}
                for dz in dzs
            ],
        }

    path = tmp_path / "episodes.jsonl"
    path.write_text(
        "".join(
            json.dumps(e) + "\n"
            for e in [
                ep(True, [-0.02, 0.01]),
                ep(True, [-0.0199]),
                ep(False, [-0.02, -0.02, -0.02]),
            ]
        )
    )
    out = tmp_path / "h.png"
    s = action_histograms([path], out, "tactile_vision")
    assert s["episodes"] == 3 and s["successful"] == 2 and s["actions"] == 3
    assert s["fraction_dz_at_max_down"] == pytest.approx(2 / 3)
    assert s["mean_force_n"] == pytest.approx(12.0) and out.stat().st_size > 1000
    assert s["mean_dy_cm"] == pytest.approx(1.0)  # units in the names
    assert s["mean_dyaw_deg"] == pytest.approx(np.degrees(0.1))
    with pytest.raises(FileNotFoundError, match="no episodes"):
        action_histograms([tmp_path / "none.jsonl"], out, "x")


def test_move_down_needs_a_model_without_pose(tiny_model, tmp_path):
    with pytest.raises(ValueError, match="needs a no_pose model"):
        move_down(tiny_model, tmp_path / "m.png")
    assert not (tmp_path / "m.png").exists()
