"""Training configs: the paper's schedule and the presets for a GPU, two CPU cores and tests."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from regrasp import fields as F
from regrasp.data.schema import KINDS
from regrasp.errors import ConfigError
from regrasp.model.config import ModelConfig, model_config

ENSEMBLE_SAMPLES = ("bootstrap", "all", "seeds")


@dataclass(frozen=True)
class TrainConfig:
    iterations: int = 9000  # the paper: 9,000 iterations of batch 16 ...
    batch_size: int = 16
    lr: float = 1e-4
    lr_drop_at: float = 7000 / 9000  # ... learning rate divided by 10 after 7,000
    lr_drop_factor: float = 0.1
    optimizer: str = "adam"  # adam | sgd
    weight_decay: float = 0.0
    seed: int = 0
    num_workers: int = 2
    # Keep the decoded training examples in memory when they fit in this many MiB (0: never),
    # then the validation examples in what is left; one process decodes each example once
    # instead of DataLoader workers every epoch.
    cache_mib: int = 0
    calib_fraction: float = 0.1  # of the training trials, for Platt scaling (paper: ~1,900)
    # An ensemble member's index (train.ensemble); -1: a single model. How a member differs
    # (ENSEMBLE_SAMPLES): "bootstrap", it trains on a bootstrap sample of the training objects
    # and calibrates on those it never drew; "all", it trains and calibrates on the single
    # model's splits from its own initialisation (member 0 is the single model itself);
    # "seeds", as "all" with its own batch order and random crops too (``draw_seed``).
    bootstrap: int = -1
    ensemble_sample: str = "bootstrap"
    val_fraction: float = 0.1  # of all trials, when no fold is given
    eval_every: int = 500
    # The log's validation accuracy every eval_every iterations, a progress figure, is taken
    # on a fixed draw of at most this many validation examples (0: all of them); metrics.json
    # always scores them all. Reading the whole split each time cost more than training at
    # 33,000 validation examples. Changes no weight.
    progress_val_examples: int = 2048
    checkpoint_every: int = 500
    kinds: tuple[str, ...] = KINDS
    label: str = F.LABEL_SIM
    # regrasp.model.config.PRECISIONS: bf16 runs the forward and backward passes under
    # bfloat16 autocast (weights, optimizer, loss and calibration stay float32). A run saves
    # what ``auto`` resolved to.
    precision: str = "auto"
    # PyTorch intra-op threads (0: the cores no other process keeps busy when the run starts,
    # regrasp.cores). Kept for the whole run and saved: the weights depend on it.
    threads: int = 0
    # The within-state ranking term (train.ranking): loss = cross-entropy + rank_weight x the
    # pairwise loss over the branches of one state; 0: the paper's loss and batches. Batches
    # then hold batch_size // rank_group states of rank_group branches each.
    rank_weight: float = 0.0
    rank_group: int = 4
    # Not the paper's: each training example's front image turned about the grey axis by a
    # random angle (train.augment.rotate_hue), as the objects' colours carry no physics.
    hue_augment: bool = False
    # The network's hidden fusion layers and last pooling for this run (ModelConfig's
    # fields of those names, saved in the checkpoint's model config); None: the preset's.
    fusion_layers: int | None = None
    pool: str | None = None
    half_turn: bool | None = None  # ModelConfig.half_turn (model.symmetry); None: the preset's
    # A student (train.student): besides each example's own label, ``teacher_actions``
    # actions per state, drawn as the planner draws its candidates, each with the privileged
    # teacher's score (``teacher``: its checkpoint; schema-5 data) as a soft target, that
    # loss weighted ``teacher_weight``. "": the paper's loss. 32 actions at weight 3: chosen
    # by cross-validation on the training objects (docs/model.md, "The learnable ceiling").
    teacher: str = ""
    teacher_actions: int = 32
    teacher_weight: float = 3.0

    @property
    def resampled(self) -> bool:
        """Whether this run is an ensemble member on a bootstrap sample of the objects."""
        return self.bootstrap >= 0 and self.ensemble_sample == "bootstrap"

    def network(self, preset: str, variant: str) -> ModelConfig:
        """The network this run trains: the preset's with the variant's inputs and this
        run's network fields (``fusion_layers``, ``pool``, ``half_turn``)."""
        return model_config(preset, variant, self.fusion_layers, self.pool, self.half_turn)

    @property
    def init_seed(self) -> int:
        """The seed of the network's initialisation: the single model's for a single model
        and for member 0 of an "all" or "seeds" ensemble, every other member its own."""
        member = self.bootstrap + 1 if self.ensemble_sample == "bootstrap" else self.bootstrap
        return self.seed + 7919 * max(member, 0)

    @property
    def draw_seed(self) -> int:
        """The seed of the batch order, the random crops and the normalisation sample: the
        run's ``seed`` (which also draws the splits), a "seeds" member's own from member 1."""
        if self.ensemble_sample == "seeds" and self.bootstrap > 0:
            return self.seed + 7919 * self.bootstrap
        return self.seed

    def __post_init__(self) -> None:
        if self.ensemble_sample not in ENSEMBLE_SAMPLES:
            raise ConfigError(
                "ensemble_sample",
                f"must be one of {', '.join(ENSEMBLE_SAMPLES)}, got {self.ensemble_sample!r}",
            )
        if not (self.teacher_weight >= 0.0 and math.isfinite(self.teacher_weight)):
            raise ConfigError(
                "teacher_weight", f"must be a finite number >= 0, got {self.teacher_weight}"
            )
        t = self.teacher_actions
        if isinstance(t, bool) or not isinstance(t, int) or not 1 <= t <= 4096:
            raise ConfigError("teacher_actions", f"must be a whole number in [1, 4096], got {t!r}")
        if not (self.rank_weight >= 0.0 and math.isfinite(self.rank_weight)):
            raise ConfigError(
                "rank_weight", f"must be a finite number >= 0, got {self.rank_weight}"
            )


TRAIN_PRESETS = {
    "paper": TrainConfig(),
    # 8 GiB: the paper's 19,350 examples decoded (280 KiB each) fit, training and validation.
    "cpu": TrainConfig(lr=1e-3, iterations=3000, cache_mib=8192),
    # Fixed ImageNet stacks: only the MLPs learn, at the cpu preset's rate.
    "lite0": TrainConfig(lr=1e-3, iterations=3000, cache_mib=8192),
    # Fine-tuned ImageNet stacks, at the paper's rate for its fine-tuned ResNet-50s.
    "lite0_tuned": TrainConfig(lr=1e-4, iterations=3000, cache_mib=8192),
    # Unit tests: one fixed thread, so runs compared bit for bit compute alike on any machine.
    "tiny": TrainConfig(
        lr=3e-3, iterations=60, num_workers=0, eval_every=20, checkpoint_every=20, threads=1
    ),
}


def train_config(
    preset: str,
    iterations: int | None = None,
    seed: int | None = None,
    workers: int | None = None,
    cache_mib: int | None = None,
    precision: str | None = None,
    threads: int | None = None,
    rank_weight: float | None = None,
    rank_group: int | None = None,
    hue_augment: bool | None = None,
    fusion_layers: int | None = None,
    pool: str | None = None,
    half_turn: bool | None = None,
) -> TrainConfig:
    """The preset's training config with the command line's overrides. Changing the
    iterations stretches the schedule: the learning-rate drop stays at 7/9 of the run."""
    cfg = TRAIN_PRESETS[preset]
    changes = {
        "iterations": iterations,
        "seed": seed,
        "num_workers": workers,
        "cache_mib": cache_mib,
        "precision": precision,
        "threads": threads,
        "rank_weight": rank_weight,
        "rank_group": rank_group,
        "hue_augment": hue_augment,
        "fusion_layers": fusion_layers,
        "pool": pool,
        "half_turn": half_turn,
    }
    return replace(cfg, **{k: v for k, v in changes.items() if v is not None})
