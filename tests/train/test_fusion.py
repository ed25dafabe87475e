"""Trainings with another network (``--fusion-layers``, ``--pool``): saved, loaded, resumed."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from regrasp.errors import ConfigError
from regrasp.model.checkpoint import load_checkpoint, model_from_checkpoint
from regrasp.train.config import TRAIN_PRESETS, train_config
from regrasp.train.loop import train

CFG = replace(TRAIN_PRESETS["tiny"], iterations=4, eval_every=2, checkpoint_every=2)


def test_the_depth_is_saved_loaded_and_kept_on_resume(small_dataset, tmp_path):
    assert train_config("tiny", fusion_layers=2, pool="avg_keypoints").pool == "avg_keypoints"
    deeper = replace(CFG, fusion_layers=2)
    train(small_dataset, tmp_path / "deep", "tactile_vision", "tiny", deeper, progress=False)
    ckpt = load_checkpoint(tmp_path / "deep")
    assert ckpt["model_config"]["fusion_layers"] == 2
    model = model_from_checkpoint(ckpt)
    assert sum(isinstance(m, torch.nn.Linear) for m in model.fuse_deeper) == 1
    with pytest.raises(ConfigError, match="fusion_layers"):  # resumed as the paper's network
        train(small_dataset, tmp_path / "deep", "tactile_vision", "tiny", CFG, resume=True)
    same = replace(CFG, iterations=6, fusion_layers=2)
    train(small_dataset, tmp_path / "deep", "tactile_vision", "tiny", same, resume=True)
    train(small_dataset, tmp_path / "paper", "tactile_vision", "tiny", CFG, progress=False)
    paper = load_checkpoint(tmp_path / "paper")
    assert paper["model_config"]["fusion_layers"] == 1
    assert not any(k.startswith("fuse_deeper") for k in paper["model"])
    explicit = replace(CFG, iterations=6, fusion_layers=1, pool="avg")  # the preset's, named
    train(small_dataset, tmp_path / "paper", "tactile_vision", "tiny", explicit, resume=True)
    with pytest.raises(ConfigError, match="pool"):
        keypoints = replace(explicit, iterations=8, pool="avg_keypoints")
        train(small_dataset, tmp_path / "paper", "tactile_vision", "tiny", keypoints, resume=True)
