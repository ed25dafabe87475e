"""Model presets and the variants of the paper's Table 1, as small frozen configs."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from regrasp.errors import ConfigError

# efficientnet_lite0: ImageNet weights shipped in an installed package (model.pretrained).
LITE0 = "efficientnet_lite0"
BACKBONES = ("resnet50", "resnet18", "small_cnn", LITE0)
POOLS = ("avg", "avg_keypoints")
# Arithmetic precision of the network: the planner's scoring (plan.scoring.FastScorer) and
# training (train.loop, bfloat16 autocast with float32 weights, loss and calibration).
# Measured on the 2-core AMX machine (regrasp plan-bench, benchmarks/bench_model.py): bf16
# halves the paper preset's decision and keeps the chosen action's float32 probability within
# 0.001 of the best, and trains the cpu preset about 1.7x faster, so ``auto`` picks it where
# the device computes bfloat16 natively and float32 elsewhere.
PRECISIONS = ("auto", "fp32", "bf16")


def resolve_precision(precision: str, device_type: str = "cpu") -> str:
    """``fp32`` or ``bf16`` for a PRECISIONS name, on a ``cpu`` or ``cuda`` device."""
    import torch

    if precision not in PRECISIONS:
        raise ConfigError("precision", f"must be one of {PRECISIONS}, got {precision!r}")
    if precision != "auto":
        return precision
    if device_type == "cuda":
        return "bf16" if torch.cuda.is_bf16_supported() else "fp32"
    return "bf16" if torch.ops.mkldnn._is_mkldnn_bf16_supported() else "fp32"


@dataclass(frozen=True)
class ModelConfig:
    """f(s, a) -> logit of grasp success. Image sizes in pixels, layer widths in units."""

    backbone: str = "resnet50"
    resize_px: int = 256  # images are rescaled to this square size ...
    crop_px: int = 224  # ... then randomly (training) or centrally (evaluation) cropped
    action_hidden: int = 1024  # two fully-connected layers
    fusion_hidden: int = 1024  # first fusion layer; the second gives the logit
    # Not the paper's above 1: hidden fusion layers (fusion_hidden units each) between the
    # sum of the state and action parts and the logit. The paper's single layer lets the
    # action change the state's score only through one ReLU; a second one composes them.
    fusion_layers: int = 1
    # POOLS: "avg", the paper's global average of each last feature map; "avg_keypoints" (not
    # the paper's) adds where each map is strongest (network.MeanAndKeypoints).
    pool: str = "avg"
    small_cnn_width: int = 32  # channels of the first small_cnn layer (doubling per layer)
    # Not the paper's (it fine-tunes): the image stacks keep the weights they start from (an
    # efficientnet_lite0's ImageNet ones), in evaluation mode; only the MLPs learn.
    frozen_backbone: bool = False
    use_vision: bool = True
    use_tactile: bool = True
    use_action: bool = True
    use_pose: bool = True  # False: the paper's variant without the end-effector pose
    # Not the paper's: the regrasp's commanded force (N) as one more action input. The paper's
    # action has only the force change, which from open fingers is relative to a released
    # force the state does not show; with it the model can tell what force it is choosing.
    use_target_force: bool = False
    # Not the paper's: every state read in the first grasps' yaw range, [-pi/2, pi/2), by the
    # gripper's half-turn symmetry (model.symmetry): the pose's yaw modulo pi, and for an odd
    # number of half-turns the GelSights exchanged and the gripper-frame motion's x, y negated.
    half_turn: bool = False

    def __post_init__(self) -> None:
        if self.backbone not in BACKBONES:
            raise ConfigError("backbone", f"must be one of {BACKBONES}, got {self.backbone!r}")
        if not 0 < self.crop_px <= self.resize_px:
            raise ConfigError(
                "crop_px", f"must be within (0, resize_px = {self.resize_px}], got {self.crop_px}"
            )
        if self.pool not in POOLS:
            raise ConfigError("pool", f"must be one of {POOLS}, got {self.pool!r}")
        if self.frozen_backbone and self.backbone != LITE0:
            raise ConfigError(
                "frozen_backbone", f"needs pretrained stacks ({LITE0}), not {self.backbone}"
            )
        if self.fusion_layers < 1:
            raise ConfigError("fusion_layers", f"must be >= 1, got {self.fusion_layers}")
        if not (self.use_vision or self.use_tactile):
            raise ConfigError("model", "needs vision, touch or both")

    @property
    def action_dim(self) -> int:
        """5 (motion, rotation, force change) + 4 (pose) + 3 (motion in the gripper frame)
        + 1 (the commanded force, ``use_target_force``)."""
        return 8 + (4 if self.use_pose else 0) + (1 if self.use_target_force else 0)

    def to_dict(self) -> dict:
        return asdict(self)


PRESETS: dict[str, ModelConfig] = {
    # The paper's network: three ResNet-50 stacks at 224 x 224, 1024-unit MLPs.
    "paper": ModelConfig(),
    # Two CPU cores: a 4-layer CNN on 96 -> 84 pixel crops (see README for the measurement).
    "cpu": ModelConfig(
        backbone="small_cnn",
        resize_px=96,
        crop_px=84,
        action_hidden=256,
        fusion_hidden=256,
        small_cnn_width=32,
    ),
    # ImageNet features that ship in an installed package (model.pretrained): EfficientNet-
    # Lite0's stacks, fixed, on whole images at 112 pixels; only the MLPs learn. Without
    # random crops each image's features are the same every time, so they are computed once
    # (Lite0Features's memo). docs/model.md, "Pretrained features": against the cpu preset.
    "lite0": ModelConfig(
        backbone=LITE0,
        resize_px=112,
        crop_px=112,
        action_hidden=256,
        fusion_hidden=256,
        frozen_backbone=True,
    ),
    # The same stacks fine-tuned, as the paper fine-tunes its ImageNet ResNet-50s.
    "lite0_tuned": ModelConfig(
        backbone=LITE0, resize_px=128, crop_px=112, action_hidden=256, fusion_hidden=256
    ),
    # Unit tests.
    "tiny": ModelConfig(
        backbone="small_cnn",
        resize_px=36,
        crop_px=32,
        action_hidden=32,
        fusion_hidden=32,
        small_cnn_width=8,
    ),
}

# Table 1's rows (+ the analysis variant without pose), as flags over the same code.
VARIANTS: dict[str, dict[str, bool]] = {
    "vision": {"use_vision": True, "use_tactile": False, "use_action": True, "use_pose": True},
    "tactile": {"use_vision": False, "use_tactile": True, "use_action": True, "use_pose": True},
    "tactile_vision": {
        "use_vision": True,
        "use_tactile": True,
        "use_action": True,
        "use_pose": True,
    },
    "tactile_vision_no_action": {
        "use_vision": True,
        "use_tactile": True,
        "use_action": False,
        "use_pose": True,
    },
    "no_pose": {"use_vision": True, "use_tactile": True, "use_action": True, "use_pose": False},
    # Not the paper's: tactile+vision with the regrasp's commanded force as an input too.
    "tactile_vision_force": {
        "use_vision": True,
        "use_tactile": True,
        "use_action": True,
        "use_pose": True,
        "use_target_force": True,
    },
    # The Feeling-of-Success models (Calandra et al. 2017): the current grasp, no action; the
    # real-data Table 1 (an imported folder has no actions: regrasp.collect.fos).
    "vision_no_action": {
        "use_vision": True,
        "use_tactile": False,
        "use_action": False,
        "use_pose": True,
    },
    "tactile_no_action": {
        "use_vision": False,
        "use_tactile": True,
        "use_action": False,
        "use_pose": True,
    },
}
NO_ACTION_VARIANTS = tuple(v for v, flags in VARIANTS.items() if not flags["use_action"])


def model_config(
    preset: str,
    variant: str,
    fusion_layers: int | None = None,
    pool: str | None = None,
    half_turn: bool | None = None,
) -> ModelConfig:
    """The preset's network with the variant's inputs; ``fusion_layers``, ``pool`` and
    ``half_turn`` override the preset's (None: keep it)."""
    if preset not in PRESETS:
        raise ConfigError("preset", f"must be one of {', '.join(PRESETS)}, got {preset!r}")
    if variant not in VARIANTS:
        raise ConfigError("variant", f"must be one of {', '.join(VARIANTS)}, got {variant!r}")
    changes = {"fusion_layers": fusion_layers, "pool": pool, "half_turn": half_turn}
    return replace(
        PRESETS[preset], **VARIANTS[variant], **{k: v for k, v in changes.items() if v is not None}
    )
