"""Training f(s, a): cross-entropy on the outcome, the paper's schedule, exact resume, DDP.

Splits: with ``folds``/``fold`` the test fold's objects are held out (the paper's K-fold by
object) and evaluated; otherwise 10% of the trials are. From the training trials another ~10%
is held out to fit Platt scaling. Splitting is by trial, so a trial's augmented examples never
straddle two splits. The batch order and the random crops are functions of (seed, iteration),
so a resumed run continues exactly as the uninterrupted one would have.

Distributed: run under ``torchrun --nproc_per_node N``; every rank trains on its own share of
each step's examples, DistributedDataParallel averages the gradients (gloo on CPU, nccl on
GPU), rank 0 writes the outputs and checks at the end that all ranks hold the same weights.
"""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F

from regrasp import fileio
from regrasp.data.dataset import GraspDataset, dataset_roots, object_folds
from regrasp.data.schema import KINDS
from regrasp.model.config import model_config
from regrasp.model.network import VisuoTactileNet, load_pretrained
from regrasp.train.checkpoint import (
    CheckpointError,
    dataset_fingerprint,
    load_checkpoint,
    save_checkpoint,
)
from regrasp.train.metrics import (
    accuracy,
    expected_calibration_error,
    fit_platt,
    reliability_diagram,
    roc_auc,
    sigmoid,
)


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
    # Keep the decoded training examples in memory when they fit in this many MiB (0: never);
    # then one process decodes each example once instead of DataLoader workers every epoch.
    cache_mib: int = 0
    calib_fraction: float = 0.1  # of the training trials, for Platt scaling (paper: ~1,900)
    val_fraction: float = 0.1  # of all trials, when no fold is given
    eval_every: int = 500
    checkpoint_every: int = 500
    kinds: tuple[str, ...] = KINDS
    label: str = "label_sim"


TRAIN_PRESETS = {
    "paper": TrainConfig(),
    "cpu": TrainConfig(lr=1e-3, iterations=3000, cache_mib=4096),
    "tiny": TrainConfig(
        lr=3e-3, iterations=60, num_workers=0, eval_every=20, checkpoint_every=20
    ),  # fmt: skip
}


def _split_trials(trial_ids: np.ndarray, fraction: float, seed: int, salt: int,
                  among: np.ndarray | None = None) -> np.ndarray:  # fmt: skip
    """Boolean mask of rows whose trial falls in a reproducible random ``fraction`` of the
    trials (of those in rows ``among``, when given); at least one trial."""
    unique = np.unique(trial_ids if among is None else trial_ids[among])
    rng = np.random.default_rng([seed, salt])
    chosen = set(unique[rng.random(len(unique)) < fraction].tolist())
    if not chosen and len(unique) > 1:
        chosen = {int(unique[rng.integers(len(unique))])}
    return np.isin(trial_ids, list(chosen))


def make_splits(root: Path | list[Path], cfg: TrainConfig, folds: int | None, fold: int | None):
    """(train, calib, val) datasets; val is the held-out fold when folds are given."""
    everything = GraspDataset(root, cfg.kinds, label=cfg.label)
    trials = everything.trial_keys()
    names = everything.object_names
    if folds:
        if fold is None or not 0 <= fold < folds:
            raise ValueError(f"--fold must be in [0, {folds}) with --folds {folds}")
        test_objects = object_folds(names.tolist(), folds, cfg.seed)[fold]
        is_val = np.isin(names, test_objects)
    else:
        is_val = _split_trials(trials, cfg.val_fraction, cfg.seed, salt=1)
    is_calib = ~is_val & _split_trials(trials, cfg.calib_fraction, cfg.seed, salt=2, among=~is_val)
    is_train = ~is_val & ~is_calib
    if not is_train.any() or not is_val.any() or not is_calib.any():
        where = ", ".join(map(str, dataset_roots(root)))
        raise ValueError(f"{where}: too few trials to split into train, calibration and "
                         f"validation ({len(np.unique(trials))} trials)")  # fmt: skip
    return tuple(everything.subset(np.nonzero(m)[0]) for m in (is_train, is_calib, is_val))


class IterationBatches(torch.utils.data.Sampler):
    """Batches for iterations [start, end): epoch e is permutation default_rng([seed, e]);
    rank r of W takes batch (i * W + r) of that sequence at iteration i."""

    def __init__(self, n: int, batch_size: int, seed: int, start: int, end: int,
                 rank: int = 0, world: int = 1):  # fmt: skip
        self.n, self.b, self.seed = n, batch_size, seed
        self.start, self.end, self.rank, self.world = start, end, rank, world

    def __len__(self) -> int:
        return max(0, self.end - self.start)

    def _epoch(self, e: int) -> np.ndarray:
        return np.random.default_rng([self.seed, e]).permutation(self.n)

    def __iter__(self):
        cache: dict[int, np.ndarray] = {}
        for it in range(self.start, self.end):
            first = (it * self.world + self.rank) * self.b
            batch = []
            for p in range(first, first + self.b):
                e = p // self.n
                if e not in cache:
                    cache = {e: self._epoch(e)}
                batch.append(int(cache[e][p % self.n]))
            yield batch


class CachedExamples(torch.utils.data.Dataset):
    """A dataset's items, decoded once and then served from memory (in this process)."""

    def __init__(self, ds: torch.utils.data.Dataset):
        self.ds = ds
        self.items: dict[int, dict[str, Any]] = {}

    def __len__(self) -> int:
        return len(self.ds)

    def __getitem__(self, i: int) -> dict[str, Any]:
        if i not in self.items:
            self.items[i] = self.ds[i]
        return self.items[i]


def example_mib(ds: torch.utils.data.Dataset) -> float:
    """Decoded size of all of ``ds`` in MiB, from its first item."""
    item = ds[0]
    per = sum(v.numel() * v.element_size() for v in item.values() if torch.is_tensor(v))
    return per * len(ds) / 2**20


def _maybe_cached(ds, cfg: TrainConfig):
    """(dataset, DataLoader workers): cached in memory with no workers when it fits (per
    process: each DDP rank caches the examples it trains on)."""
    if cfg.cache_mib > 0 and example_mib(ds) <= cfg.cache_mib:
        return CachedExamples(ds), 0
    return ds, cfg.num_workers


def _loader(ds: GraspDataset, sampler=None, batch_size: int = 64, workers: int = 0):
    kwargs: dict[str, Any] = {"num_workers": workers}
    if workers > 0:  # JAX or EGL may already run in this process: never fork it
        kwargs["multiprocessing_context"] = multiprocessing.get_context("spawn")
    if sampler is not None:
        return torch.utils.data.DataLoader(ds, batch_sampler=sampler, **kwargs)
    return torch.utils.data.DataLoader(ds, batch_size=batch_size, shuffle=False, **kwargs)


def fit_normalization(model: VisuoTactileNet, train: GraspDataset, seed: int) -> None:
    """Action statistics from all training rows, tactile difference scale from a sample."""
    from regrasp.data.dataset import action_vector

    vec = action_vector(train.vectors("action"), train.vectors("pose"),
                        train.vectors("action_gripper_frame"))  # fmt: skip
    x = model.action_columns(torch.from_numpy(vec))
    model.action_mean.copy_(x.mean(0))
    model.action_std.copy_(x.std(0).clamp_min(1e-6))
    rng = np.random.default_rng(seed)
    rows = rng.choice(len(train), size=min(64, len(train)), replace=False)
    diffs = []
    for r in rows:
        item = train[int(r)]
        for side in ("left", "right"):
            d = item[f"tactile_{side}"].float() - item[f"tactile_{side}_background"].float()
            diffs.append(d.reshape(-1, 3) / 255.0)
    std = torch.cat(diffs).std(0).clamp_min(1e-3)
    model.tactile_std.copy_(std.view(1, 3, 1, 1))


@torch.no_grad()
def predict_logits(model: VisuoTactileNet, ds: GraspDataset,
                   workers: int = 0) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    model.eval()
    logits, labels = [], []
    for batch in _loader(ds, batch_size=64, workers=workers):
        logits.append(model(batch).float().cpu().numpy())
        labels.append(batch["label"].numpy())
    model.train()
    return np.concatenate(logits), np.concatenate(labels)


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


def _weights_in_sync(model: torch.nn.Module, world: int) -> bool:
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


def train(data: str | Path | list[str | Path], out: str | Path, variant: str, preset: str,
          cfg: TrainConfig | None = None, folds: int | None = None, fold: int | None = None,
          pretrained: str | None = None, resume: bool = False, progress: bool = True,
          stop_after: int | None = None) -> dict[str, Any]:  # fmt: skip
    """Train one model; write checkpoint.pt, metrics.json, log.csv, reliability.png.

    ``stop_after`` ends this run early at that iteration with a checkpoint (a time slice of
    a longer job); ``resume`` continues it exactly. Metrics are written when it completes."""
    data = dataset_roots(data)
    out = Path(out)
    cfg = cfg or TRAIN_PRESETS.get(preset, TrainConfig())
    mcfg = model_config(preset, variant)
    if cfg.iterations < 1:
        raise ValueError(f"--iterations must be at least 1, got {cfg.iterations}")
    rank, world, device = _ddp()
    train_ds, calib_ds, val_ds = make_splits(data, cfg, folds, fold)
    ckpt_path = out / "checkpoint.pt"
    if ckpt_path.exists() and not resume:
        raise FileExistsError(f"{ckpt_path} exists: pass --resume to continue it, or a new --out")
    torch.manual_seed(cfg.seed)
    model = VisuoTactileNet(mcfg)
    fingerprint = dataset_fingerprint(data)
    start = 0
    state = None
    if resume and ckpt_path.exists():
        state = load_checkpoint(ckpt_path, variant)
        if state["preset"] != preset:
            raise CheckpointError(
                f"{ckpt_path}: a '{state['preset']}' preset model, not '{preset}'"
            )
        if state["dataset_fingerprint"] != fingerprint:
            raise ValueError(
                f"{ckpt_path} was trained on another dataset than {', '.join(map(str, data))}"
            )
        model.load_state_dict(state["model"])
        start = int(state["iteration"])
    else:
        if pretrained:
            load_pretrained(model, pretrained)
        fit_normalization(model, train_ds, cfg.seed)
    model.to(device)
    net = torch.nn.parallel.DistributedDataParallel(model) if world > 1 else model
    if cfg.optimizer == "adam":
        opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    elif cfg.optimizer == "sgd":
        opt = torch.optim.SGD(net.parameters(), lr=cfg.lr, momentum=0.9,
                              weight_decay=cfg.weight_decay)  # fmt: skip
    else:
        raise ValueError(f"optimizer must be adam or sgd, got {cfg.optimizer!r}")
    drop = max(1, round(cfg.lr_drop_at * cfg.iterations))
    sched = torch.optim.lr_scheduler.MultiStepLR(opt, [drop], gamma=cfg.lr_drop_factor)
    if state is not None:
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
    if rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        config = {"variant": variant, "preset": preset, "data": [str(d) for d in data],
                  "folds": folds,
                  "fold": fold, "train": asdict(cfg), "model": mcfg.to_dict(),
                  "world_size": world}  # fmt: skip
        fileio.write_text(out / "config.json", json.dumps(config, indent=2))
    end = cfg.iterations if stop_after is None else min(cfg.iterations, int(stop_after))
    sampler = IterationBatches(len(train_ds), cfg.batch_size, cfg.seed, start, end, rank, world)
    meta = {"model": net.module if world > 1 else net, "variant": variant, "preset": preset,
            "train_config": asdict(cfg), "dataset": fingerprint, "optimizer": opt,
            "scheduler": sched}  # fmt: skip
    t0 = time.perf_counter()
    seen = _run(net, sampler, train_ds, val_ds, opt, sched, cfg, start, end, device, rank, out,
                meta, progress)  # fmt: skip
    wall = time.perf_counter() - t0
    metrics: dict[str, Any] = {}
    if end < cfg.iterations:
        return metrics
    in_sync = _weights_in_sync(net, world) if world > 1 else True
    if rank == 0:
        metrics = _finish(model, calib_ds, val_ds, cfg, out, meta)
        metrics.update(examples_per_s=seen * world / max(wall, 1e-9), wall_s=wall,
                       world_size=world, ddp_ranks_in_sync=in_sync, variant=variant,
                       preset=preset, folds=folds, fold=fold, n_train=len(train_ds),
                       n_calib=len(calib_ds), n_val=len(val_ds))  # fmt: skip
        fileio.write_text(out / "metrics.json", json.dumps(metrics, indent=2))
    if world > 1:
        dist.barrier()
    return metrics


def _run(net, sampler, train_ds, val_ds, opt, sched, cfg, start, end, device, rank, out, meta,
         progress) -> int:  # fmt: skip
    """The iterations; returns the examples this rank trained on."""
    from tqdm import tqdm

    log_path = out / "log.csv"
    new_log = rank == 0 and (start == 0 or not log_path.exists())
    log = open(log_path, "w" if new_log else "a", newline="") if rank == 0 else None
    writer = csv.writer(log) if log else None
    if new_log:
        writer.writerow(["iteration", "loss", "lr", "val_accuracy"])
    seen = 0
    bar = tqdm(total=len(sampler), disable=not progress or rank != 0, desc="train", unit="it")
    net.train()
    try:
        data, workers = _maybe_cached(train_ds, cfg)
        loader = _loader(data, sampler, workers=workers)
        for it, batch in zip(range(start, end), loader, strict=True):
            gen = torch.Generator().manual_seed(cfg.seed * 1_000_003 + it)
            batch = {k: (v.to(device) if torch.is_tensor(v) else v) for k, v in batch.items()}
            loss = F.binary_cross_entropy_with_logits(net(batch, gen), batch["label"].float())
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            seen += len(batch["label"])
            done = it + 1
            bar.update(1)
            bar.set_postfix(loss=f"{loss.item():.3f}")
            if rank != 0:
                continue
            val_acc = ""
            if done % cfg.eval_every == 0 or done == cfg.iterations:
                logits, labels = predict_logits(meta["model"], val_ds)
                val_acc = f"{accuracy(sigmoid(logits), labels):.4f}"
            writer.writerow([done, f"{loss.item():.5f}", f"{sched.get_last_lr()[0]:.3g}", val_acc])
            if done % cfg.checkpoint_every == 0 or done in (end, cfg.iterations):
                log.flush()
                save_checkpoint(out / "checkpoint.pt", iteration=done, **meta)
    finally:
        bar.close()
        if log:
            log.close()
    return seen


def _finish(model, calib_ds, val_ds, cfg, out, meta) -> dict[str, Any]:
    """Platt scaling on the calibration split, metrics on validation, final checkpoint."""
    calib_logits, calib_labels = predict_logits(model, calib_ds)
    a, b = fit_platt(calib_logits, calib_labels)
    model.platt.copy_(torch.tensor([a, b]))
    logits, labels = predict_logits(model, val_ds)
    raw, calibrated = sigmoid(logits), sigmoid(a * logits + b)
    reliability_diagram(labels, raw, calibrated, out / "reliability.png")
    majority = max(labels.mean(), 1 - labels.mean())
    meta = {**meta, "extra": {"platt": [a, b]}}
    save_checkpoint(out / "checkpoint.pt", iteration=cfg.iterations, **meta)
    return {
        "val_accuracy": accuracy(raw, labels),
        "val_accuracy_calibrated": accuracy(calibrated, labels),
        "val_auc": roc_auc(logits, labels),
        "ece_before": expected_calibration_error(raw, labels),
        "ece_after": expected_calibration_error(calibrated, labels),
        "chance": float(majority),
        "platt": [a, b],
        "iterations": cfg.iterations,
    }


def train_config(preset: str, iterations: int | None = None, seed: int | None = None,
                 workers: int | None = None,
                 cache_mib: int | None = None) -> TrainConfig:  # fmt: skip
    """The preset's training config with the command line's overrides. Changing the
    iterations stretches the schedule: the learning-rate drop stays at 7/9 of the run."""
    cfg = TRAIN_PRESETS[preset]
    changes = {
        "iterations": iterations,
        "seed": seed,
        "num_workers": workers,
        "cache_mib": cache_mib,
    }
    return replace(cfg, **{k: v for k, v in changes.items() if v is not None})
