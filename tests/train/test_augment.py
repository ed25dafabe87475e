"""The front camera's hue turns (train.augment) and what they change in a training."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import torch
from tests.train.test_train import assert_same_weights

from regrasp.errors import ConfigError
from regrasp.model.checkpoint import load_checkpoint
from regrasp.train.augment import hue_rotation_matrices, rotate_hue
from regrasp.train.config import TRAIN_PRESETS
from regrasp.train.loop import train

CFG = replace(TRAIN_PRESETS["tiny"], iterations=4, eval_every=2, checkpoint_every=2)


def _images(n: int = 6) -> torch.Tensor:
    return torch.randint(0, 256, (n, 5, 7, 3), generator=torch.Generator().manual_seed(1)).to(
        torch.uint8
    )


def test_a_third_of_a_turn_moves_each_channel_to_the_next_and_a_whole_turn_none():
    m = hue_rotation_matrices(
        torch.tensor([0.0, 2 * math.pi / 3, 2 * math.pi], dtype=torch.float64)
    )
    torch.testing.assert_close(m[0], torch.eye(3).double(), rtol=0, atol=1e-12)
    torch.testing.assert_close(m[2], torch.eye(3).double(), rtol=0, atol=1e-12)
    red, green, blue = torch.eye(3).double()
    torch.testing.assert_close(m[1] @ red, green, rtol=0, atol=1e-12)
    torch.testing.assert_close(m[1] @ green, blue, rtol=0, atol=1e-12)
    torch.testing.assert_close(m[1] @ blue, red, rtol=0, atol=1e-12)


def test_turns_keep_grey_and_the_channel_sum_and_differ_per_example():
    m = hue_rotation_matrices(torch.rand(50, dtype=torch.float64) * 2 * math.pi)
    torch.testing.assert_close(m @ torch.ones(3).double(), torch.ones(50, 3).double())
    torch.testing.assert_close(torch.ones(3).double() @ m, torch.ones(50, 3).double())
    torch.testing.assert_close(m @ m.transpose(1, 2), torch.eye(3).double().expand(50, 3, 3))

    grey = torch.full((4, 3, 3, 3), 77, dtype=torch.uint8)
    assert torch.equal(rotate_hue(grey, torch.Generator().manual_seed(0)), grey)
    x = _images()
    a = rotate_hue(x, torch.Generator().manual_seed(3))
    assert torch.equal(a, rotate_hue(x, torch.Generator().manual_seed(3)))  # seeded
    assert a.dtype == torch.uint8 and a.shape == x.shape
    changed = [not torch.equal(a[i], x[i]) for i in range(len(x))]
    assert all(changed)
    turns = [(a[i].float() - a[0].float()).abs().mean() for i in range(1, len(x))]
    assert len({round(float(t), 3) for t in turns}) > 1  # each example its own angle
    with pytest.raises(ValueError, match="uint8"):
        rotate_hue(x.float(), torch.Generator())


def test_the_turns_change_a_vision_model_and_leave_a_tactile_one_bit_for_bit(
    small_dataset, tmp_path
):
    hue = replace(CFG, hue_augment=True)
    assert_same_weights(small_dataset, tmp_path / "tactile", CFG, hue)  # reads no RGB
    for name, cfg in (("off", CFG), ("on", hue)):
        train(small_dataset, tmp_path / name, "vision", "tiny", cfg, progress=False)
    off, on = (load_checkpoint(tmp_path / name)["model"] for name in ("off", "on"))
    assert any(not torch.equal(off[k], on[k]) for k in off if off[k].is_floating_point())
    with pytest.raises(ConfigError, match="hue_augment"):  # resumed with the other setting
        train(small_dataset, tmp_path / "on", "vision", "tiny", CFG, progress=False, resume=True)
