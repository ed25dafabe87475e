"""The paper's action-conditional visuo-tactile network f(s, a) (section IV-A, Fig. 3).

Three image stacks (front RGB, left and right GelSight; the two tactile stacks share weights)
give their penultimate-layer features; GelSight input is the difference to the pre-contact
frame. A two-layer MLP embeds the action. Late fusion: two fully-connected layers to a logit
(``fusion_layers`` > 1, not the paper's, adds hidden ones).
The first fusion layer is split into a state part and an action part (the same linear map as
on the concatenation), so a planner encodes the state once and scores thousands of actions.
Input normalisation and Platt calibration are buffers: they travel inside the checkpoint.
"""

from __future__ import annotations

from pathlib import Path

import torch
import torch.nn.functional as F
import torchvision
from torch import nn

from regrasp import fields
from regrasp.data.dataset import POSE_COLUMNS, TARGET_FORCE_COLUMN
from regrasp.errors import ConfigError, RegraspError
from regrasp.model.config import LITE0, ModelConfig
from regrasp.model.pretrained import (
    LITE0_CHANNELS,
    LITE0_MEAN,
    LITE0_STD,
    Lite0Features,
    load_lite0,
)
from regrasp.model.safe_load import load_tensors
from regrasp.model.symmetry import canonical_action_vectors, exchanged_sides

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def resize_uint8(images: torch.Tensor, size_px: int, fast: bool = True) -> torch.Tensor:
    """(B, H, W, 3) uint8 -> (B, 3, size, size) uint8: antialiased bilinear, rounded to whole
    values. ``fast``: torch's uint8 kernel (CPU only; ten times faster here than on floats);
    otherwise on floats, rounded (on a GPU; within 1 of the fast path)."""
    x = images.permute(0, 3, 1, 2)  # channels-last memory, as the uint8 kernel wants it
    size = (size_px, size_px)
    if fast:
        return F.interpolate(x, size=size, mode="bilinear", align_corners=False, antialias=True)
    x = F.interpolate(x.float(), size=size, mode="bilinear", align_corners=False, antialias=True)
    return x.round_().clamp_(0, 255).to(torch.uint8)


class MeanAndKeypoints(nn.Module):
    """(B, C, H, W) -> (B, 3C): each channel's mean and where it is, the x and y (in [-1, 1],
    left to right and top to bottom) averaged under the softmax of the channel over the image
    (the spatial soft-argmax of Levine, Finn et al., JMLR 2016). The mean alone, the paper's
    global pooling, keeps what is seen and drops where."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, c, h, w = x.shape
        weights = torch.softmax(x.flatten(2), dim=-1).view(b, c, h, w)
        xs = torch.linspace(-1.0, 1.0, w, device=x.device, dtype=x.dtype)
        ys = torch.linspace(-1.0, 1.0, h, device=x.device, dtype=x.dtype)
        where_x = (weights.sum(dim=2) * xs).sum(dim=-1)
        where_y = (weights.sum(dim=3) * ys).sum(dim=-1)
        return torch.cat([x.mean(dim=(2, 3)), where_x, where_y], dim=1)


def _pool(cfg: ModelConfig) -> tuple[nn.Module, int]:
    """The backbone's last pooling and how many features it makes of each channel."""
    if cfg.pool == "avg_keypoints":
        return MeanAndKeypoints(), 3
    return nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Flatten()), 1


def small_cnn(width: int, pool: nn.Module) -> tuple[nn.Module, int]:
    """Four stride-2 conv layers and ``pool``: a backbone for two CPU cores; (module, the
    last layer's channels)."""
    layers, c_in = [], 3
    for i, k in enumerate((5, 3, 3, 3)):
        c_out = width * 2**i
        layers += [
            nn.Conv2d(c_in, c_out, k, stride=2, padding=k // 2, bias=False),
            nn.BatchNorm2d(c_out),
            nn.ReLU(inplace=True),
        ]
        c_in = c_out
    return nn.Sequential(*layers, pool), c_in


def backbone(cfg: ModelConfig) -> tuple[nn.Module, int]:
    """(module mapping (B, 3, H, W) -> (B, F), F); ResNets lose their classifier layer."""
    pool, per_channel = _pool(cfg)
    if cfg.backbone == "small_cnn":
        net, channels = small_cnn(cfg.small_cnn_width, pool)
        return net, channels * per_channel
    if cfg.backbone == LITE0:
        return Lite0Features(pool, memo=cfg.frozen_backbone), LITE0_CHANNELS * per_channel
    net = getattr(torchvision.models, cfg.backbone)(weights=None)
    features = net.fc.in_features * per_channel
    net.avgpool, net.fc = pool, nn.Identity()
    return net, features


class VisuoTactileNet(nn.Module):
    """See the module docstring. Batches are dicts of the dataset's tensors (uint8 images)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.cfg = cfg
        state_features = 0
        if cfg.use_vision:
            self.vision, f = backbone(cfg)
            state_features += f
        if cfg.use_tactile:
            self.tactile, f = backbone(cfg)  # one module for both GelSights: shared weights
            state_features += 2 * f
        self.fuse_state = nn.Linear(state_features, cfg.fusion_hidden)
        if cfg.use_action:
            self.action_mlp = nn.Sequential(
                nn.Linear(cfg.action_dim, cfg.action_hidden),
                nn.ReLU(inplace=True),
                nn.Linear(cfg.action_hidden, cfg.action_hidden),
                nn.ReLU(inplace=True),
            )
            self.fuse_action = nn.Linear(cfg.action_hidden, cfg.fusion_hidden, bias=False)
        deeper = []  # empty at the paper's 1: no weights, so its checkpoints load unchanged
        for _ in range(cfg.fusion_layers - 1):  # each its own weights
            deeper += [nn.Linear(cfg.fusion_hidden, cfg.fusion_hidden), nn.ReLU(inplace=True)]
        self.fuse_deeper = nn.Sequential(*deeper)
        self.head = nn.Linear(cfg.fusion_hidden, 1)
        mean, std = (
            (LITE0_MEAN, LITE0_STD) if cfg.backbone == LITE0 else (IMAGENET_MEAN, IMAGENET_STD)
        )
        self.register_buffer("rgb_mean", torch.tensor(mean).view(1, 3, 1, 1))
        self.register_buffer("rgb_std", torch.tensor(std).view(1, 3, 1, 1))
        self.register_buffer("tactile_std", torch.ones(1, 3, 1, 1))
        self.register_buffer("action_mean", torch.zeros(cfg.action_dim))
        self.register_buffer("action_std", torch.ones(cfg.action_dim))
        self.register_buffer("platt", torch.tensor([1.0, 0.0]))  # p = sigmoid(a * logit + b)
        for stack in self.image_stacks():
            stack.requires_grad_(not cfg.frozen_backbone)

    def image_stack_names(self) -> list[str]:
        """Which of the vision and tactile stacks this network has."""
        return [n for n in ("vision", "tactile") if hasattr(self, n)]

    def image_stacks(self) -> list[nn.Module]:
        """The vision and tactile stacks this network has."""
        return [getattr(self, n) for n in self.image_stack_names()]

    def remember_images(self, on: bool) -> None:
        """Whether fixed stacks (``frozen_backbone``) remember the images they saw
        (``Lite0Features``'s memo; off: every image computed afresh, as a new state is).
        Stacks that learn never remember."""
        for stack in self.image_stacks():
            if isinstance(stack, Lite0Features) and self.cfg.frozen_backbone:
                stack.memo = {} if on else None

    def train(self, mode: bool = True) -> VisuoTactileNet:
        """As nn.Module's, but frozen stacks (``frozen_backbone``) stay in evaluation mode:
        their batch-norm statistics and dropout are the pretrained network's."""
        super().train(mode)
        if self.cfg.frozen_backbone:
            for stack in self.image_stacks():
                stack.eval()
        return self

    # ------------------------------------------------------------ inputs
    def _resized(self, x: torch.Tensor) -> torch.Tensor:
        return resize_uint8(x, self.cfg.resize_px, fast=x.device.type == "cpu")

    def _crop(self, x: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
        """A random crop per example when training (``generator`` seeds it), else the
        centre."""
        cfg = self.cfg
        margin = cfg.resize_px - cfg.crop_px
        if self.training and margin > 0:
            offsets = torch.randint(0, margin + 1, (x.shape[0], 2), generator=generator)
            crops = [
                img[:, i : i + cfg.crop_px, j : j + cfg.crop_px]
                for img, (i, j) in zip(x, offsets.tolist(), strict=True)
            ]
            return torch.stack(crops)
        m = margin // 2
        return x[:, :, m : m + cfg.crop_px, m : m + cfg.crop_px]

    def _compute(self, x: torch.Tensor, image: bool = False) -> torch.Tensor:
        """``x`` in the layers' dtype: float32, or bfloat16 for a copy converted with
        ``.to(torch.bfloat16)`` (``plan.scoring.FastScorer``), whose images also go
        channels-last (oneDNN's fast layout for bfloat16 convolutions)."""
        dtype = self.head.weight.dtype
        if dtype == torch.float32:
            return x
        x = x.to(dtype)
        return x.contiguous(memory_format=torch.channels_last) if image else x

    def _rgb(self, batch, generator) -> torch.Tensor:
        x = self._resized(batch[fields.RGB].to(self.rgb_mean.device))
        x = self._crop(x, generator).float() / 255.0
        return self._compute((x - self.rgb_mean.float()) / self.rgb_std.float(), image=True)

    def _tactile(self, batch, side: str, generator) -> torch.Tensor:
        """The difference of the resized image to the resized pre-contact frame (resized in
        one call), cropped."""
        image, background = fields.state_images(batch, side)
        both = torch.cat([image, background.to(image.device)]).to(self.rgb_mean.device)
        resized_image, resized_background = self._resized(both).chunk(2)
        diff = fields.tactile_difference(resized_image, resized_background)
        return self._compute(self._crop(diff, generator) / self.tactile_std.float(), image=True)

    def action_columns(self, action_vector: torch.Tensor) -> torch.Tensor:
        """The paper's 12 numbers, 8 without the pose (the no_pose variant), and the commanded
        force after them with ``use_target_force`` (not normalised)."""
        a = action_vector.to(self.action_mean.device).float()
        if self.cfg.half_turn:
            a = canonical_action_vectors(a)
        pose = range(POSE_COLUMNS.start, POSE_COLUMNS.stop)
        keep = [c for c in range(TARGET_FORCE_COLUMN) if self.cfg.use_pose or c not in pose]
        if self.cfg.use_target_force:
            keep.append(TARGET_FORCE_COLUMN)
        return a[:, keep]

    def action_input(self, action_vector: torch.Tensor) -> torch.Tensor:
        """The action columns normalised by the training set's statistics."""
        a = self.action_columns(action_vector)
        return self._compute((a - self.action_mean.float()) / self.action_std.float())

    # ------------------------------------------------------------ network
    def encode_state(self, batch: dict, generator: torch.Generator | None = None) -> torch.Tensor:
        """The state's share of the first fusion layer, (B, fusion_hidden): computed once per
        decision by a planner."""
        feats = []
        with torch.set_grad_enabled(torch.is_grad_enabled() and not self.cfg.frozen_backbone):
            if self.cfg.use_vision:
                feats.append(self.vision(self._rgb(batch, generator)))
            if self.cfg.use_tactile:
                left, right = (self._tactile(batch, side, generator) for side in fields.SIDES)
                left, right = self.tactile(torch.cat([left, right])).chunk(2)  # shared weights
                if self.cfg.half_turn:
                    left, right = self._half_turned(batch, left, right)
                feats += [left, right]
        return self.fuse_state(torch.cat(feats, dim=1))

    def _half_turned(self, batch: dict, left: torch.Tensor, right: torch.Tensor):
        """The two GelSights' features, exchanged for the states an odd number of half-turns
        from the canonical yaw range (``model.symmetry``)."""
        if fields.POSE not in batch:
            raise RegraspError("a half_turn model reads the state's pose: the batch has none")
        swap = exchanged_sides(torch.as_tensor(batch[fields.POSE]).reshape(-1, 4))
        swap = swap.to(left.device)[:, None]
        return torch.where(swap, right, left), torch.where(swap, left, right)

    def score(self, state: torch.Tensor, action_vector: torch.Tensor | None) -> torch.Tensor:
        """Logits (N,) for states (N or 1, fusion_hidden) and action vectors (N, 13)."""
        h = state
        if self.cfg.use_action:
            h = h + self.fuse_action(self.action_mlp(self.action_input(action_vector)))
        return self.head(self.fuse_deeper(F.relu(h))).squeeze(-1).float()

    def forward(self, batch: dict, generator: torch.Generator | None = None) -> torch.Tensor:
        return self.score(self.encode_state(batch, generator), batch.get(fields.ACTION_VECTOR))

    @torch.no_grad()
    def predict_proba(self, batch: dict) -> torch.Tensor:
        """Calibrated success probabilities (Platt scaling fitted after training)."""
        was_training = self.training
        self.eval()
        try:
            a, b = self.platt
            return torch.sigmoid(a * self(batch) + b)
        finally:
            self.train(was_training)


def load_packaged_weights(model: VisuoTactileNet) -> list[str]:
    """Give an efficientnet_lite0 network's image stacks the ImageNet weights its package
    ships (model.pretrained); returns the stacks loaded (none for other backbones)."""
    if model.cfg.backbone != LITE0:
        return []
    load_lite0(model.image_stacks())
    return model.image_stack_names()


def load_pretrained(model: VisuoTactileNet, path: str | Path) -> list[str]:
    """Initialise the image stacks from a torchvision state dict (e.g. ImageNet ResNet-50);
    returns the stacks loaded. Only safe tensors are read (weights_only=True)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file (pretrained weights)")
    if model.cfg.backbone not in ("resnet50", "resnet18"):
        raise ConfigError(
            "pretrained", f"needs a ResNet preset (paper); this one uses {model.cfg.backbone}"
        )
    state = load_tensors(path, "torch state dict")
    if not isinstance(state, dict):
        raise RegraspError(f"{path}: expected a state dict, got {type(state).__name__}")
    state = {k: v for k, v in state.items() if not k.startswith("fc.")}
    loaded = []
    for name in ("vision", "tactile"):
        if hasattr(model, name):
            try:
                missing, unexpected = getattr(model, name).load_state_dict(state, strict=False)
            except RuntimeError as exc:  # shape mismatches
                raise RegraspError(f"{path} does not fit a {model.cfg.backbone}: {exc}") from exc
            if missing or unexpected:
                raise RegraspError(
                    f"{path} does not fit a {model.cfg.backbone}: missing "
                    f"{missing[:3]}, unexpected {unexpected[:3]}"
                )
            loaded.append(name)
    return loaded
