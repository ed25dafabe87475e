"""The network: shapes, weight tying, what each variant ignores, fast scoring, overfitting."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch
import torchvision

from regrasp.model.config import VARIANTS, model_config
from regrasp.model.network import VisuoTactileNet, load_pretrained


def make_batch(n: int, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    batch = {
        k: torch.randint(0, 256, (n, 24, 32, 3), dtype=torch.uint8, generator=g)
        for k in (
            "tactile_left",
            "tactile_right",
            "tactile_left_background",
            "tactile_right_background",
        )
    }
    batch["rgb"] = torch.randint(0, 256, (n, 32, 32, 3), dtype=torch.uint8, generator=g)
    paper, force = torch.randn(n, 12, generator=g), torch.randn(n, 1, generator=g)
    batch["action_vector"] = torch.cat([paper, force], dim=1)  # the 12 numbers, then the force
    return batch


def model(variant: str, seed: int = 0) -> VisuoTactileNet:
    torch.manual_seed(seed)
    return VisuoTactileNet(model_config("tiny", variant)).eval()


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_shapes(variant):
    m, b = model(variant), make_batch(5)
    assert m(b).shape == (5,)
    assert m.encode_state(b).shape == (5, m.cfg.fusion_hidden)
    assert torch.all((m.predict_proba(b) > 0) & (m.predict_proba(b) < 1))


def test_tactile_stacks_share_weights():
    m = model("tactile")
    assert not hasattr(m, "vision")
    backbones = [mod for mod in m.modules() if isinstance(mod, torch.nn.Conv2d)]
    assert len(backbones) == 4  # one 4-layer stack, used for both sensors
    b = make_batch(4)
    m.train()
    m.tactile.zero_grad()
    m.score(m.encode_state(b), b["action_vector"]).sum().backward()
    first = m.tactile[0].weight
    assert first.grad is not None and first.grad.abs().sum() > 0
    swapped = dict(
        b,
        tactile_left=b["tactile_right"],
        tactile_right=b["tactile_left"],
        tactile_left_background=b["tactile_right_background"],
        tactile_right_background=b["tactile_left_background"],
    )
    m.eval()
    feats = m.tactile(m._tactile(b, "left", None))
    feats_swapped = m.tactile(m._tactile(swapped, "right", None))
    torch.testing.assert_close(feats, feats_swapped)  # the same network for either side


def _changed(b: dict, key: str, seed: int = 9) -> dict:
    other = make_batch(len(b["rgb"]), seed)
    return dict(b, **{key: other[key]})


@pytest.mark.parametrize(
    "variant, ignored, used",
    [
        ("vision", ["tactile_left", "tactile_right"], ["rgb", "action_vector"]),
        ("tactile", ["rgb"], ["tactile_left", "tactile_right", "action_vector"]),
        ("tactile_vision_no_action", ["action_vector"], ["rgb", "tactile_left"]),
        ("tactile_vision", [], ["rgb", "tactile_left", "tactile_right", "action_vector"]),
    ],
)
def test_each_variant_ignores_what_it_must(variant, ignored, used):
    m, b = model(variant), make_batch(6)
    base = m(b)
    for key in ignored:
        torch.testing.assert_close(m(_changed(b, key)), base, msg=key)
    for key in used:
        assert not torch.allclose(m(_changed(b, key)), base), key


def test_no_pose_ignores_the_pose_but_not_the_motion():
    m, b = model("no_pose"), make_batch(6)
    base = m(b)
    moved_pose = dict(b, action_vector=b["action_vector"].clone())
    moved_pose["action_vector"][:, 5:9] += 3.0
    torch.testing.assert_close(m(moved_pose), base)
    moved = dict(b, action_vector=b["action_vector"].clone())
    moved["action_vector"][:, 0:3] += 1.0
    assert not torch.allclose(m(moved), base)


@pytest.mark.parametrize(
    "variant, reads", [("tactile_vision", False), ("tactile_vision_force", True)]
)
def test_only_the_force_variant_reads_the_commanded_force(variant, reads):
    m, b = model(variant), make_batch(6)
    assert m.cfg.action_dim == (13 if reads else 12)
    pressed = dict(b, action_vector=b["action_vector"].clone())
    pressed["action_vector"][:, 12] += 5.0
    assert torch.allclose(m(pressed), m(b)) is not reads
    moved = dict(b, action_vector=b["action_vector"].clone())
    moved["action_vector"][:, 4] += 1.0  # the force change: read by both
    assert not torch.allclose(m(moved), m(b))


def test_state_encoded_once_scores_many_actions_like_the_full_network():
    m = model("tactile_vision")
    one = make_batch(1)
    actions = torch.randn(50, 13)
    fast = m.score(m.encode_state(one), actions)
    repeated = {k: v.expand(50, *v.shape[1:]) for k, v in one.items() if k != "action_vector"}
    naive = m(dict(repeated, action_vector=actions))
    torch.testing.assert_close(fast, naive, rtol=1e-5, atol=1e-5)


def test_deeper_fusion_has_its_own_layers_and_scores_states_once():
    paper = model("tactile_vision")
    assert not any(k.startswith("fuse_deeper") for k in paper.state_dict())  # old files load
    torch.manual_seed(0)
    cfg = replace(model_config("tiny", "tactile_vision"), fusion_layers=3)
    m = VisuoTactileNet(cfg).eval()
    first, second = (mod for mod in m.fuse_deeper if isinstance(mod, torch.nn.Linear))
    assert first.weight.data_ptr() != second.weight.data_ptr()  # not one layer used twice
    extra = sum(p.numel() for p in m.parameters()) - sum(p.numel() for p in paper.parameters())
    assert extra == 2 * (cfg.fusion_hidden**2 + cfg.fusion_hidden)
    one, actions = make_batch(1), torch.randn(40, 13)
    repeated = {k: v.expand(40, *v.shape[1:]) for k, v in one.items() if k != "action_vector"}
    fast = m.score(m.encode_state(one), actions)
    torch.testing.assert_close(fast, m(dict(repeated, action_vector=actions)))
    with torch.no_grad():
        second.weight.zero_()
        second.bias.fill_(0.5)
    constant = m.score(m.encode_state(one), actions)  # the last hidden layer feeds the logit
    torch.testing.assert_close(constant, constant[:1].expand(40))
    with pytest.raises(ValueError, match="fusion_layers must be >= 1"):
        replace(cfg, fusion_layers=0)


def test_keypoints_say_where_each_map_is_strongest():
    from regrasp.model.network import MeanAndKeypoints

    maps = torch.zeros(2, 3, 5, 7)
    maps[0, 0, 4, 6] = maps[0, 1, 0, 0] = maps[1, 2, 1, 5] = 30.0  # one peak per map
    out = MeanAndKeypoints()(maps)
    assert out.shape == (2, 9)
    torch.testing.assert_close(out[:, :3], maps.mean(dim=(2, 3)))
    x, y = out[:, 3:6], out[:, 6:]
    torch.testing.assert_close(x[0, :2], torch.tensor([1.0, -1.0]), atol=1e-4, rtol=0)
    torch.testing.assert_close(y[0, :2], torch.tensor([1.0, -1.0]), atol=1e-4, rtol=0)
    where = torch.tensor([-1 + 2 * 5 / 6, -1 + 2 * 1 / 4])  # column 5 of 7, row 1 of 5
    torch.testing.assert_close(out[1, [5, 8]], where, atol=1e-4, rtol=0)
    torch.testing.assert_close(out[0, [5, 8]], torch.zeros(2))  # flat: the middle


@pytest.mark.parametrize("backbone", ["small_cnn", "resnet18"])
def test_keypoint_pooling_feeds_three_numbers_a_channel_and_scores_states_once(backbone):
    cfg = replace(model_config("tiny", "tactile_vision"), backbone=backbone, pool="avg_keypoints")
    torch.manual_seed(0)
    m = VisuoTactileNet(cfg).eval()
    avg = VisuoTactileNet(replace(cfg, pool="avg"))
    assert m.fuse_state.in_features == 3 * avg.fuse_state.in_features
    one, actions = make_batch(1), torch.randn(30, 13)
    repeated = {k: v.expand(30, *v.shape[1:]) for k, v in one.items() if k != "action_vector"}
    fast = m.score(m.encode_state(one), actions)
    torch.testing.assert_close(fast, m(dict(repeated, action_vector=actions)))
    with pytest.raises(ValueError, match="pool must be one of"):
        replace(cfg, pool="max")


def test_tiny_model_overfits_a_tiny_dataset():
    torch.manual_seed(0)
    m = VisuoTactileNet(model_config("tiny", "tactile_vision")).train()
    b = make_batch(16, seed=3)
    y = torch.tensor([0.0, 1.0] * 8)
    opt = torch.optim.Adam(m.parameters(), lr=3e-3)
    for _ in range(200):
        loss = torch.nn.functional.binary_cross_entropy_with_logits(m(b), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    m.eval()
    assert ((m(b) > 0).float() == y).all() and loss.item() < 0.1


def test_pretrained_resnet_weights_load(tmp_path):
    cfg = replace(
        model_config("tiny", "tactile_vision"), backbone="resnet18", resize_px=40, crop_px=32
    )
    reference = torchvision.models.resnet18(weights=None)
    path = tmp_path / "resnet18.pth"
    torch.save(reference.state_dict(), path)
    m = VisuoTactileNet(cfg)
    assert load_pretrained(m, path) == ["vision", "tactile"]
    torch.testing.assert_close(m.vision.conv1.weight, reference.conv1.weight)
    torch.testing.assert_close(m.tactile.layer4[1].conv2.weight, reference.layer4[1].conv2.weight)
    torch.save(torchvision.models.resnet50(weights=None).state_dict(), tmp_path / "r50.pth")
    with pytest.raises(ValueError, match="does not fit a resnet18"):
        load_pretrained(VisuoTactileNet(cfg), tmp_path / "r50.pth")
    with pytest.raises(FileNotFoundError, match="no such file"):
        load_pretrained(m, tmp_path / "missing.pth")
    with pytest.raises(ValueError, match="needs a ResNet preset"):
        load_pretrained(model("vision"), path)


def test_unknown_preset_or_variant():
    with pytest.raises(ValueError, match="preset must be one of .*'huge'"):
        model_config("huge", "vision")
    with pytest.raises(ValueError, match="variant must be one of .*'smell'"):
        model_config("tiny", "smell")


def test_uint8_resize_matches_the_float_path_and_keeps_image_and_background_paired():
    from regrasp.model.network import resize_uint8

    g = torch.Generator().manual_seed(1)
    images = torch.randint(0, 256, (4, 120, 160, 3), dtype=torch.uint8, generator=g)
    fast, slow = resize_uint8(images, 96), resize_uint8(images, 96, fast=False)
    assert fast.dtype == slow.dtype == torch.uint8 and fast.shape == (4, 3, 96, 96)
    assert (fast.int() - slow.int()).abs().max() <= 1  # the kernels round alike
    exact = torch.nn.functional.interpolate(
        images.permute(0, 3, 1, 2).float(), size=(96, 96), mode="bilinear", antialias=True
    )
    error = (fast.float() - exact).abs()  # only rounding (and fixed-point weights) apart
    assert error.max() < 1.01 and error.mean() < 0.3
    # Training crops at random, but an image and its own background get the same crop: an
    # unchanged GelSight has a zero difference image.
    m = model("tactile").train()
    b = make_batch(6)
    b["tactile_left"] = b["tactile_left_background"].clone()
    diff = m._tactile(b, "left", torch.Generator().manual_seed(0))
    assert diff.shape == (6, 3, m.cfg.crop_px, m.cfg.crop_px) and torch.all(diff == 0)
    b["tactile_left"][:, 10, 10] += 1  # one pixel changed is seen
    assert torch.any(m._tactile(b, "left", torch.Generator().manual_seed(0)) != 0)
