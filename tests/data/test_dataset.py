"""The PyTorch dataset over a collected folder, and splits by object."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from regrasp.data.dataset import GraspDataset
from regrasp.data.shards import DatasetError
from regrasp.data.splits import object_folds, split_rows, subsets


def test_items_and_filters(small_dataset):
    ds = GraspDataset(small_dataset)
    assert len(ds) == 18  # 6 trials x (grasp, hold, release)
    item = ds[0]
    for name in ("rgb", "tactile_left", "tactile_right", "tactile_left_background"):
        assert item[name].dtype == torch.uint8 and item[name].ndim == 3
    assert item["action_vector"].shape == (13,)
    np.testing.assert_array_equal(item["action_vector"][:5], item["action"])
    np.testing.assert_array_equal(item["action_vector"][5:9], item["pose"])
    assert item["action_vector"][12] == item["force_after"]  # the commanded force
    assert item["action_vector"][4] == pytest.approx(item["force_after"] - item["force_before"])
    assert item["label"].item() in (0.0, 1.0)
    grasps = GraspDataset(small_dataset, kinds=["grasp"])
    assert len(grasps) == 6 and {grasps[i]["kind"] for i in range(6)} == {"grasp"}
    one = ds.object_names[0]
    only = GraspDataset(small_dataset, objects=[one])
    assert set(only.object_names) == {one} and len(only) == int((ds.object_names == one).sum())


def test_dataloader_workers_open_their_own_files(small_dataset):
    ds = GraspDataset(small_dataset, kinds=["grasp"])
    ds[0]  # the parent opens a handle; the dataset must still pickle into spawned workers
    loader = torch.utils.data.DataLoader(
        ds, batch_size=3, num_workers=2, multiprocessing_context="spawn"
    )
    batches = list(loader)
    assert sum(len(b["label"]) for b in batches) == 6
    assert batches[0]["rgb"].dtype == torch.uint8 and batches[0]["rgb"].shape[0] == 3
    ds.close()


def test_object_folds_partition_the_objects():
    names = [f"o{i}" for i in range(10)] * 3
    folds = object_folds(names, 3, seed=0)
    assert sorted(sum(folds, [])) == sorted(set(names))
    assert all(3 <= len(f) <= 4 for f in folds)
    assert folds == object_folds(names, 3, seed=0) != object_folds(names, 3, seed=1)
    with pytest.raises(ValueError, match="folds"):
        object_folds(["a", "b"], 3)


def test_fold_split_never_shares_an_object(small_dataset):
    everything = GraspDataset(small_dataset)
    k = min(3, len(set(everything.object_names)))
    for fold in range(k):
        masks = split_rows(everything, 0, 0.1, 0.1, k, fold)
        parts = subsets(everything, masks)
        train = set(parts["train"].object_names) | set(parts["calib"].object_names)
        assert not train & set(parts["val"].object_names)
        assert sum(len(p) for p in parts.values()) == len(everything)
        assert sum(m.astype(int) for m in masks.values()).tolist() == [1] * len(everything)


def test_missing_or_empty_folder_is_an_error(tmp_path):
    with pytest.raises(DatasetError, match="no such dataset folder"):
        GraspDataset(tmp_path / "nope")
    with pytest.raises(DatasetError, match="no finalized shard"):
        GraspDataset(tmp_path)


def test_a_forked_worker_reopens_files(small_dataset):
    ds = GraspDataset(small_dataset, kinds=["grasp"])
    ds[0]
    parent_handles = dict(ds._files)
    ds._pid = -1  # as seen from a forked child: another process id
    ds[1]
    assert all(ds._files[k] is not parent_handles.get(k) for k in ds._files)
    for f in parent_handles.values():
        f.close()
    ds.close()


def test_several_folders_read_as_one(small_dataset, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(small_dataset, copy)
    one, both = GraspDataset(small_dataset), GraspDataset([small_dataset, copy])
    assert len(both) == 2 * len(one)
    keys = both.trial_keys()
    # the same trial ids in two folders are two trials
    assert len(np.unique(keys)) == 2 * len(np.unique(one.trial_keys()))
    np.testing.assert_array_equal(one.trial_keys(), one.vectors("trial_id"))
    with pytest.raises(DatasetError, match="given twice"):
        GraspDataset([small_dataset, small_dataset])
    with pytest.raises(DatasetError, match="no such dataset folder"):
        GraspDataset([small_dataset, tmp_path / "none"])


def test_the_example_grid_shows_a_branchs_state_images(branched_dataset, tmp_path):
    """A branch stores no images of its own; the grid shows its state's, never black."""
    import h5py
    from PIL import Image

    from regrasp import fields as F
    from regrasp.data.shards import list_shards
    from regrasp.data.summary import _tile, render_grid

    shard = list_shards(branched_dataset)[0]
    with h5py.File(shard, "r") as f:
        rows = f[F.STATE_ROW][:]
        r = next(i for i, s in enumerate(rows) if s != i)  # a branch
        assert not f[F.RGB][r].any()  # nothing of its own
        ex = {k: f[k][rows[r]] for k in F.IMAGE_FIELDS}
        ex |= {k: f[k][r] for k in (F.ACTION, F.LABEL_SIM, F.KIND, F.OBJECT_NAME)}
        ex |= {k: f[k][r] for k in (F.FORCE_BEFORE, F.FORCE_AFTER)}
    front = np.asarray(_tile(ex))[2:122, 2:122]
    assert front.mean() > 20  # the state's front image
    png = render_grid(branched_dataset, tmp_path / "grid.png", 6, 0)
    grid = np.asarray(Image.open(png).convert("RGB"))
    fronts = [grid[y + 2 : y + 122, x + 2 : x + 122] for y in (0, 166) for x in (0, 452, 904)]
    assert all(f.mean() > 20 for f in fronts if f.size)  # no example without its images
