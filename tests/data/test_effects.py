"""`dataset effects`: the success tables count every trial once, in the right cell."""

from __future__ import annotations

import numpy as np

from regrasp import fields as F
from regrasp.data.dataset import GraspDataset
from regrasp.data.effects import _cells, action_effects, format_effects


def test_cells_include_the_upper_edge():
    edges = np.array([4.0, 8.0, 12.0])
    assert _cells(np.array([4.0, 7.99, 8.0, 12.0]), edges).tolist() == [0, 0, 1, 1]


def test_every_trial_is_counted_in_its_cell(small_dataset):
    e = action_effects(small_dataset)
    grasps = GraspDataset(small_dataset, kinds=("grasp",))
    held = grasps.vectors(F.LABEL_SIM).astype(float)
    force = grasps.vectors(F.FORCE_AFTER)
    assert e["trials"] == len(grasps) == sum(e["by_force_trials"])
    assert sum(map(sum, e["by_dz_and_height_trials"])) == len(grasps)
    assert e["force_edges_n"][0] == 4.0 and e["force_edges_n"][-1] == 25.0  # the config's range
    band = _cells(force, np.array(e["force_edges_n"]))
    for i, rate in enumerate(e["by_force"]):
        want = held[band == i].mean() if (band == i).any() else None
        assert rate == want
    assert "Success by the regrasp's force" in format_effects(e)
