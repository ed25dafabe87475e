"""Building one training run: the model (new or resumed), its normalisation, optimizer and
schedule, the machine-dependent settings (precision, threads) and the DDP process group."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist

from regrasp import fields as F
from regrasp.cores import threads_for
from regrasp.data.dataset import GraspDataset, action_vector
from regrasp.data.schema import UNBRANCHED_SCHEMA_VERSION
from regrasp.data.shards import COLLECTION_FILE, dataset_fingerprint, read_collection
from regrasp.errors import ConfigError, RegraspError
from regrasp.model.checkpoint import (
    CHECKPOINT_FILE,
    CheckpointError,
    load_checkpoint,
    save_checkpoint,
)
from regrasp.model.config import ModelConfig, resolve_precision
from regrasp.model.network import VisuoTactileNet, load_packaged_weights, load_pretrained
from regrasp.train.config import TrainConfig


@dataclass
class Run:
    """One training run's parts: what the iterations, the checkpoints and the end need."""

    model: VisuoTactileNet  # the model itself (``net`` may wrap it in DDP)
    net: torch.nn.Module
    opt: torch.optim.Optimizer
    sched: Any
    cfg: TrainConfig
    variant: str
    preset: str
    out: Path
    splits: dict[str, torch.utils.data.Dataset]  # GraspDatasets (validation: maybe cached)
    fingerprint: str
    sim_config: dict | None
    rank: int = 0
    world: int = 1
    device: torch.device = torch.device("cpu")
    start: int = 0  # first iteration of this process's share of the run
    # the schema of the training data (3 without counterfactual branches): a checkpoint of
    # unbranched data stays readable by a regrasp that predates schema 4
    schema_version: int = UNBRANCHED_SCHEMA_VERSION
    teacher: Any = None  # a student's dense targets (train.student.TeacherTargets)

    def save(self, iteration: int, extra: dict | None = None) -> None:
        save_checkpoint(
            self.out / CHECKPOINT_FILE,
            model=self.model,
            variant=self.variant,
            preset=self.preset,
            iteration=iteration,
            train_config=asdict(self.cfg),
            dataset=self.fingerprint,
            optimizer=self.opt,
            scheduler=self.sched,
            extra=extra,
            sim_config=self.sim_config,
            schema_version=self.schema_version,
        )


def fit_normalization(model: VisuoTactileNet, train: GraspDataset, seed: int) -> None:
    """Action statistics from all training rows (a model with an action), tactile difference
    scale from a sample."""
    if model.cfg.use_action:
        vec = action_vector(
            train.vectors(F.ACTION),
            train.vectors(F.POSE),
            train.vectors(F.ACTION_GRIPPER_FRAME),
            train.vectors(F.FORCE_AFTER),
        )
        x = model.action_columns(torch.from_numpy(vec))
        model.action_mean.copy_(x.mean(0))
        model.action_std.copy_(x.std(0).clamp_min(1e-6))
    rng = np.random.default_rng(seed)
    rows = rng.choice(len(train), size=min(64, len(train)), replace=False)
    diffs = []
    for r in rows:
        item = train[int(r)]
        for side in F.SIDES:
            diffs.append(F.tactile_difference(*F.state_images(item, side)).reshape(-1, 3))
    std = torch.cat(diffs).std(0).clamp_min(1e-3)
    model.tactile_std.copy_(std.view(1, 3, 1, 1))


def _ddp() -> tuple[int, int, torch.device]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not dist.is_initialized():
        backend = "nccl" if torch.cuda.is_available() else "gloo"
        dist.init_process_group(backend)
    rank = dist.get_rank() if world > 1 else 0
    if torch.cuda.is_available():
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
        torch.cuda.set_device(device)
    else:
        device = torch.device("cpu")
    return rank, world, device


def weights_in_sync(model: torch.nn.Module, world: int) -> bool:
    """All ranks hold identical parameters (a checksum per rank, gathered). BatchNorm running
    statistics are per rank after the last step (DDP syncs buffers at the start of a forward),
    so rank 0's are broadcast: rank 0's model is the one saved."""
    for buf in model.buffers():
        dist.broadcast(buf, 0)
    total = torch.zeros(2, dtype=torch.float64, device=next(model.parameters()).device)
    for t in model.parameters():
        t64 = t.detach().double()
        total += torch.stack([t64.sum(), (t64 * t64).sum()])
    gathered = [torch.zeros_like(total) for _ in range(world)]
    dist.all_gather(gathered, total)
    return all(torch.equal(g, gathered[0]) for g in gathered)


def data_sim_config(roots: list[Path]) -> dict | None:
    """The simulation config the data was collected with (``SimConfig.to_dict``); None when a
    folder has no collection metadata. Folders collected in different worlds are refused."""
    configs = [
        read_collection(r).get("collect_config", {}).get("sim")
        if (r / COLLECTION_FILE).is_file()
        else None
        for r in roots
    ]
    if any(c != configs[0] for c in configs):
        raise RegraspError(
            f"{', '.join(map(str, roots))}: collected with different "
            "simulation configs (or simulated and real grasps); train on one "
            "world's data"
        )
    return configs[0]


def optimizer(cfg: TrainConfig, params) -> torch.optim.Optimizer:
    """The config's optimizer, fused (one kernel for all parameters: 4 ms of a 45 ms cpu-preset
    step here in the for-loop form)."""
    if cfg.optimizer == "adam":
        return torch.optim.Adam(params, lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)
    if cfg.optimizer == "sgd":
        return torch.optim.SGD(
            params, lr=cfg.lr, momentum=0.9, weight_decay=cfg.weight_decay, fused=True
        )
    raise ConfigError("optimizer", f"must be adam or sgd, got {cfg.optimizer!r}")


def _resumed(ckpt_path: Path, variant: str, preset: str, fingerprint: str, roots) -> dict | None:
    """The checkpoint a resumed run continues (None when there is none yet), checked to be
    of this preset and this dataset."""
    if not ckpt_path.exists():
        return None
    state = load_checkpoint(ckpt_path, variant)
    if state["preset"] != preset:
        raise CheckpointError(f"{ckpt_path}: a '{state['preset']}' preset model, not '{preset}'")
    if state["dataset_fingerprint"] != fingerprint:
        raise CheckpointError(
            f"{ckpt_path} was trained on another dataset than {', '.join(map(str, roots))}"
        )
    return state


def build_run(
    roots: list[Path],
    out: Path,
    variant: str,
    preset: str,
    cfg: TrainConfig,
    splits: dict[str, GraspDataset],
    pretrained: str | None,
    resume: bool,
) -> Run:
    """The model (new, or the checkpoint's to resume), its optimizer and schedule."""
    rank, world, device = _ddp()
    ckpt_path = out / CHECKPOINT_FILE
    torch.manual_seed(cfg.init_seed)  # an ensemble member's own init
    model = VisuoTactileNet(cfg.network(preset, variant))
    fingerprint = dataset_fingerprint(roots)
    state = _resumed(ckpt_path, variant, preset, fingerprint, roots) if resume else None
    cfg = _resolved(cfg, device, world, None if state is None else state["train_config"])
    if state is not None:
        _same_loss(cfg, state["train_config"], ckpt_path)
        _same_network(model.cfg, state["model_config"], ckpt_path)
    torch.set_num_threads(cfg.threads)
    if state is not None:
        model.load_state_dict(state["model"])
    else:
        load_packaged_weights(model)  # an efficientnet_lite0's ImageNet stacks
        if pretrained:
            load_pretrained(model, pretrained)
        fit_normalization(model, splits["train"], cfg.draw_seed)
    model.to(device, memory_format=torch.channels_last)  # oneDNN's fast convolution layout
    net = torch.nn.parallel.DistributedDataParallel(model) if world > 1 else model
    opt = optimizer(cfg, [p for p in net.parameters() if p.requires_grad])
    drop = max(1, round(cfg.lr_drop_at * cfg.iterations))
    sched = torch.optim.lr_scheduler.MultiStepLR(opt, [drop], gamma=cfg.lr_drop_factor)
    if state is not None:
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
    return Run(
        model,
        net,
        opt,
        sched,
        cfg,
        variant,
        preset,
        out,
        splits,
        fingerprint,
        data_sim_config(roots),
        rank,
        world,
        device,
        0 if state is None else int(state["iteration"]),
        data_schema_version(roots),
    )


def _same_loss(cfg: TrainConfig, saved: dict, path: Path) -> None:
    """A resumed run trains with the loss and batches it started with."""
    for name in ("rank_weight", "rank_group", "hue_augment"):
        was = saved.get(name, getattr(TrainConfig, name))
        if getattr(cfg, name) != was:
            raise ConfigError(
                name, f"was {was} in {path}; resume with the same value (or train anew)"
            )


def _same_network(cfg: ModelConfig, saved: dict, path: Path) -> None:
    """A resumed run keeps its network's fusion depth and pooling (the preset's value and
    the same value given explicitly are one network)."""
    for name in ("fusion_layers", "pool"):
        was = saved.get(name, getattr(ModelConfig, name))
        if getattr(cfg, name) != was:
            raise ConfigError(
                name, f"was {was!r} in {path}; resume with the same value (or train anew)"
            )


def data_schema_version(roots: list[Path]) -> int:
    """The newest schema among the data folders' collection metadata (3 where none says)."""
    versions = [
        int(read_collection(r).get("schema_version", UNBRANCHED_SCHEMA_VERSION))
        if (r / COLLECTION_FILE).is_file()
        else UNBRANCHED_SCHEMA_VERSION
        for r in roots
    ]
    return max(versions)


def _resolved(
    cfg: TrainConfig, device: torch.device, world: int, saved: dict | None = None
) -> TrainConfig:
    """``cfg`` with its machine-dependent settings fixed: the precision that ``auto`` means on
    ``device`` and the thread count (``threads`` 0: the cores free now, shared by the local DDP
    ranks). A resumed run keeps what the run it continues resolved: the weights depend on
    both."""
    saved = saved or {}
    precision = saved.get("precision", "auto") if cfg.precision == "auto" else cfg.precision
    threads = cfg.threads or saved.get("threads", 0)
    if not threads:
        local = int(os.environ.get("LOCAL_WORLD_SIZE", world))
        threads = max(1, threads_for() // local) if local > 1 else threads_for()
    return replace(cfg, precision=resolve_precision(precision, device.type), threads=threads)
