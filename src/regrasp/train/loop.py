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
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as nnf

from regrasp import fields as F
from regrasp import fileio
from regrasp.cores import threads_for
from regrasp.data.dataset import GraspDataset, action_vector, dataset_roots
from regrasp.data.shards import COLLECTION_FILE, dataset_fingerprint, read_collection
from regrasp.data.splits import member_subsets, save_splits, split_rows
from regrasp.errors import ConfigError, RegraspError
from regrasp.model.checkpoint import (
    CHECKPOINT_FILE,
    CheckpointError,
    load_checkpoint,
    save_checkpoint,
)
from regrasp.model.config import NO_ACTION_VARIANTS, model_config, resolve_precision
from regrasp.model.network import VisuoTactileNet, load_pretrained
from regrasp.train.batching import (
    CachedExamples,
    IterationBatches,
    example_mib,
    loader,
    maybe_cached,
    predict_logits,
)
from regrasp.train.config import TRAIN_PRESETS, TrainConfig
from regrasp.train.metrics import (
    accuracy,
    expected_calibration_error,
    fit_platt,
    reliability_diagram,
    roc_auc,
    sigmoid,
)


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

    def save(self, iteration: int, extra: dict | None = None) -> None:
        save_checkpoint(self.out / CHECKPOINT_FILE, model=self.model, variant=self.variant,
                        preset=self.preset, iteration=iteration,
                        train_config=asdict(self.cfg), dataset=self.fingerprint,
                        optimizer=self.opt, scheduler=self.sched, extra=extra,
                        sim_config=self.sim_config)  # fmt: skip


def fit_normalization(model: VisuoTactileNet, train: GraspDataset, seed: int) -> None:
    """Action statistics from all training rows (a model with an action), tactile difference
    scale from a sample."""
    if model.cfg.use_action:
        vec = action_vector(train.vectors(F.ACTION), train.vectors(F.POSE),
                            train.vectors(F.ACTION_GRIPPER_FRAME),
                            train.vectors(F.FORCE_AFTER))  # fmt: skip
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


def data_sim_config(roots: list[Path]) -> dict | None:
    """The simulation config the data was collected with (``SimConfig.to_dict``); None when a
    folder has no collection metadata. Folders collected in different worlds are refused."""
    configs = [read_collection(r).get("collect_config", {}).get("sim")
               if (r / COLLECTION_FILE).is_file() else None for r in roots]  # fmt: skip
    if any(c != configs[0] for c in configs):
        raise RegraspError(f"{', '.join(map(str, roots))}: collected with different "
                           "simulation configs (or simulated and real grasps); train on one "
                           "world's data")  # fmt: skip
    return configs[0]


def optimizer(cfg: TrainConfig, params) -> torch.optim.Optimizer:
    """The config's optimizer, fused (one kernel for all parameters: 4 ms of a 45 ms cpu-preset
    step here in the for-loop form)."""
    if cfg.optimizer == "adam":
        return torch.optim.Adam(params, lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)
    if cfg.optimizer == "sgd":
        return torch.optim.SGD(params, lr=cfg.lr, momentum=0.9, weight_decay=cfg.weight_decay,
                               fused=True)  # fmt: skip
    raise ConfigError("optimizer", f"must be adam or sgd, got {cfg.optimizer!r}")


def _build(roots: list[Path], out: Path, variant: str, preset: str, cfg: TrainConfig,
           splits: dict[str, GraspDataset], pretrained: str | None,
           resume: bool) -> Run:  # fmt: skip
    """The model (new, or the checkpoint's to resume), its optimizer and schedule."""
    rank, world, device = _ddp()
    ckpt_path = out / CHECKPOINT_FILE
    torch.manual_seed(cfg.seed + 7919 * (cfg.bootstrap + 1))  # an ensemble member's own init
    model = VisuoTactileNet(model_config(preset, variant))
    fingerprint = dataset_fingerprint(roots)
    state = None
    if resume and ckpt_path.exists():
        state = load_checkpoint(ckpt_path, variant)
        if state["preset"] != preset:
            raise CheckpointError(f"{ckpt_path}: a '{state['preset']}' preset model, not "
                                  f"'{preset}'")  # fmt: skip
        if state["dataset_fingerprint"] != fingerprint:
            raise CheckpointError(f"{ckpt_path} was trained on another dataset than "
                                  f"{', '.join(map(str, roots))}")  # fmt: skip
    cfg = _resolved(cfg, device, world, None if state is None else state["train_config"])
    torch.set_num_threads(cfg.threads)
    if state is not None:
        model.load_state_dict(state["model"])
    else:
        if pretrained:
            load_pretrained(model, pretrained)
        fit_normalization(model, splits["train"], cfg.seed)
    model.to(device, memory_format=torch.channels_last)  # oneDNN's fast convolution layout
    net = torch.nn.parallel.DistributedDataParallel(model) if world > 1 else model
    opt = optimizer(cfg, net.parameters())
    drop = max(1, round(cfg.lr_drop_at * cfg.iterations))
    sched = torch.optim.lr_scheduler.MultiStepLR(opt, [drop], gamma=cfg.lr_drop_factor)
    if state is not None:
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
    return Run(model, net, opt, sched, cfg, variant, preset, out, splits, fingerprint,
               data_sim_config(roots), rank, world, device,
               0 if state is None else int(state["iteration"]))  # fmt: skip


def _resolved(cfg: TrainConfig, device: torch.device, world: int,
              saved: dict | None = None) -> TrainConfig:  # fmt: skip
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


def train(data: str | Path | list[str | Path], out: str | Path, variant: str, preset: str,
          cfg: TrainConfig | None = None, folds: int | None = None, fold: int | None = None,
          pretrained: str | None = None, resume: bool = False, progress: bool = True,
          stop_after: int | None = None) -> dict[str, Any]:  # fmt: skip
    """Train one model; write checkpoint.pt, splits.json, metrics.json, log.csv,
    reliability.png.

    ``stop_after`` ends this run early at that iteration with a checkpoint (a time slice of
    a longer job); ``resume`` continues it exactly. Metrics are written when it completes."""
    roots, out = dataset_roots(data), Path(out)
    cfg = cfg or TRAIN_PRESETS.get(preset, TrainConfig())
    model_config(preset, variant)  # a bad name fails before any data is read
    if cfg.iterations < 1:
        raise ConfigError("iterations", f"must be at least 1, got {cfg.iterations}")
    if cfg.threads < 0:
        raise ConfigError("threads", f"must be at least 1 (0: automatic), got {cfg.threads}")
    everything = GraspDataset(roots, cfg.kinds, label=cfg.label)
    if model_config(preset, variant).use_action and not everything.has_actions():
        raise ConfigError(
            "variant",
            f"{variant} conditions on an action and a pose, which "
            f"the grasps in {', '.join(map(str, roots))} lack (imported real "
            f"grasps); train a no-action variant: {', '.join(NO_ACTION_VARIANTS)}",
        )
    masks = split_rows(everything, cfg.seed, cfg.calib_fraction, cfg.val_fraction, folds, fold,
                       cfg.calibrate_on)  # fmt: skip
    masks, parts = member_subsets(everything, masks, cfg.seed, cfg.bootstrap)
    if (out / CHECKPOINT_FILE).exists() and not resume:
        raise ConfigError("resume", f"is needed to continue {out / CHECKPOINT_FILE} (or train "
                                    "into a new folder)")  # fmt: skip
    threads_before = torch.get_num_threads()
    try:  # the run's thread count (set by _build), this process's own again afterwards
        run = _build(roots, out, variant, preset, cfg, parts, pretrained, resume)
        return _run(run, everything, masks, roots, folds, fold, stop_after, progress)
    finally:
        torch.set_num_threads(threads_before)


def _run(run: Run, everything: GraspDataset, masks: dict, roots: list[Path],
         folds: int | None, fold: int | None, stop_after: int | None,
         progress: bool) -> dict[str, Any]:  # fmt: skip
    """Write the run's config and splits, train, calibrate and write the metrics."""
    cfg, out, variant, preset = run.cfg, run.out, run.variant, run.preset
    if run.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        config = {"variant": variant, "preset": preset, "data": [str(d) for d in roots],
                  "folds": folds, "fold": fold, "train": asdict(cfg),
                  "model": run.model.cfg.to_dict(), "world_size": run.world}  # fmt: skip
        fileio.write_text(out / "config.json", json.dumps(config, indent=2))
        save_splits(out, everything, masks)
    end = cfg.iterations if stop_after is None else min(cfg.iterations, int(stop_after))
    t0 = time.perf_counter()
    seen = _iterate(run, end, progress)
    wall = time.perf_counter() - t0
    metrics: dict[str, Any] = {}
    if end < cfg.iterations:
        return metrics
    in_sync = _weights_in_sync(run.net, run.world) if run.world > 1 else True
    if run.rank == 0:
        metrics = _finish(run)
        n = {f"n_{name}": len(ds) for name, ds in run.splits.items()}
        metrics.update(examples_per_s=seen * run.world / max(wall, 1e-9), wall_s=wall,
                       world_size=run.world, ddp_ranks_in_sync=in_sync, variant=variant,
                       preset=preset, folds=folds, fold=fold, **n)  # fmt: skip
        fileio.write_text(out / "metrics.json", json.dumps(metrics, indent=2))
    if run.world > 1:
        dist.barrier()
    return metrics


def _iterate(run: Run, end: int, progress: bool) -> int:
    """Iterations [run.start, end); returns the examples this rank trained on."""
    from tqdm import tqdm

    cfg, out, rank = run.cfg, run.out, run.rank
    sampler = IterationBatches(len(run.splits["train"]), cfg.batch_size, cfg.seed, run.start,
                               end, rank, run.world)  # fmt: skip
    log_path = out / "log.csv"
    new_log = rank == 0 and (run.start == 0 or not log_path.exists())
    if rank == 0 and not new_log:
        _truncate_log(log_path, run.start)
    log = open(log_path, "w" if new_log else "a", newline="") if rank == 0 else None
    writer = csv.writer(log) if log else None
    if new_log:
        writer.writerow(["iteration", "loss", "lr", "val_accuracy"])
    seen = 0
    bar = tqdm(total=len(sampler), disable=not progress or rank != 0, desc="train", unit="it")
    run.net.train()
    try:
        data, workers = _cached(run)
        for it, batch in zip(range(run.start, end), loader(data, sampler, workers=workers),
                             strict=True):  # fmt: skip
            loss = _step(run, batch, it)
            seen += len(batch[F.LABEL])
            done = it + 1
            bar.update(1)
            bar.set_postfix(loss=f"{loss:.3f}")
            if rank != 0:
                continue
            val_acc = ""
            if done % cfg.eval_every == 0 or done == cfg.iterations:
                # a progress figure, in the training's precision (metrics.json: float32)
                logits, labels = predict_logits(run.model, run.splits["val"],
                                                precision=cfg.precision)  # fmt: skip
                val_acc = f"{accuracy(sigmoid(logits), labels):.4f}"
            writer.writerow([done, f"{loss:.5f}", f"{run.sched.get_last_lr()[0]:.3g}", val_acc])
            if done % cfg.checkpoint_every == 0 or done in (end, cfg.iterations):
                log.flush()
                run.save(done)
    finally:
        bar.close()
        if log:
            log.close()
    return seen


def _cached(run: Run) -> tuple[torch.utils.data.Dataset, int]:
    """(training examples, DataLoader workers): the training examples decoded once and kept
    in memory when they fit in ``cache_mib``, then the validation examples (validated every
    ``eval_every`` iterations and at the end) in what is left."""
    cfg = run.cfg
    data, workers = maybe_cached(run.splits["train"], cfg.cache_mib, cfg.num_workers)
    left = cfg.cache_mib - (example_mib(data) if isinstance(data, CachedExamples) else 0)
    run.splits["val"] = maybe_cached(run.splits["val"], left, 0)[0]
    return data, workers


def _truncate_log(path: Path, last_iteration: int) -> None:
    """Keep the log's rows up to the checkpoint a run resumes from: a run stopped between
    checkpoints logged iterations that the resumed run computes again."""
    lines = path.read_text().splitlines(keepends=True)
    kept = lines[:1] + [
        line
        for line in lines[1:]
        if (it := line.split(",", 1)[0]).isdigit() and int(it) <= last_iteration
    ]
    fileio.write_text(path, "".join(kept))


def _step(run: Run, batch: dict, it: int) -> float:
    """One optimisation step on a batch; the random crops are seeded by (seed, iteration)."""
    gen = torch.Generator().manual_seed(run.cfg.seed * 1_000_003 + it)
    loss = train_step(run.net, run.opt, batch, gen, run.cfg.precision, run.device)
    run.sched.step()
    return loss


def train_step(net: torch.nn.Module, opt: torch.optim.Optimizer, batch: dict,
               generator: torch.Generator, precision: str,
               device: torch.device) -> float:  # fmt: skip
    """Forward, cross-entropy, backward, update; returns the loss. ``precision`` ``bf16``
    runs the passes under bfloat16 autocast; the logits and the loss are float32."""
    batch = {k: (v.to(device) if torch.is_tensor(v) else v) for k, v in batch.items()}
    with torch.autocast(device.type, dtype=torch.bfloat16, enabled=precision == "bf16"):
        logits = net(batch, generator)
    loss = nnf.binary_cross_entropy_with_logits(logits.float(), batch[F.LABEL].float())
    opt.zero_grad(set_to_none=True)
    loss.backward()
    opt.step()
    return loss.item()


def _finish(run: Run) -> dict[str, Any]:
    """Platt scaling on the calibration split, metrics on validation, final checkpoint."""
    model = run.model
    calib_logits, calib_labels = predict_logits(model, run.splits["calib"])
    a, b = fit_platt(calib_logits, calib_labels)
    model.platt.copy_(torch.tensor([a, b]))
    logits, labels = predict_logits(model, run.splits["val"])
    raw, calibrated = sigmoid(logits), sigmoid(a * logits + b)
    reliability_diagram(labels, raw, calibrated, run.out / "reliability.png")
    majority = max(labels.mean(), 1 - labels.mean())
    run.save(run.cfg.iterations, extra={"platt": [a, b]})
    return {
        "val_accuracy": accuracy(raw, labels),
        "val_accuracy_calibrated": accuracy(calibrated, labels),
        "val_auc": roc_auc(logits, labels),
        "ece_before": expected_calibration_error(raw, labels),
        "ece_after": expected_calibration_error(calibrated, labels),
        "chance": float(majority),
        "platt": [a, b],
        "iterations": run.cfg.iterations,
    }
