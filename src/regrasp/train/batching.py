"""Batches for training and prediction: a resumable batch order, an in-memory cache of
decoded examples, DataLoaders that never fork a process running JAX or EGL."""

from __future__ import annotations

import multiprocessing
from typing import Any

import numpy as np
import torch

from regrasp import fields as F
from regrasp.data.dataset import GraspDataset
from regrasp.model.network import VisuoTactileNet


class IterationBatches(torch.utils.data.Sampler):
    """Batches for iterations [start, end): epoch e is permutation default_rng([seed, e]);
    rank r of W takes batch (i * W + r) of that sequence at iteration i."""

    def __init__(
        self,
        n: int,
        batch_size: int,
        seed: int,
        start: int,
        end: int,
        rank: int = 0,
        world: int = 1,
    ):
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


def maybe_cached(ds, cache_mib: float, num_workers: int):
    """(dataset, DataLoader workers): cached in memory with no workers when it fits (per
    process: each DDP rank caches the examples it trains on)."""
    if cache_mib > 0 and len(ds) and example_mib(ds) <= cache_mib:
        return CachedExamples(ds), 0
    return ds, num_workers


def loader(ds: GraspDataset, sampler=None, batch_size: int = 64, workers: int = 0):
    kwargs: dict[str, Any] = {"num_workers": workers}
    if workers > 0:  # JAX or EGL may already run in this process: never fork it
        kwargs["multiprocessing_context"] = multiprocessing.get_context("spawn")
    if sampler is not None:
        return torch.utils.data.DataLoader(ds, batch_sampler=sampler, **kwargs)
    return torch.utils.data.DataLoader(ds, batch_size=batch_size, shuffle=False, **kwargs)


@torch.no_grad()
def predict_logits(
    model: VisuoTactileNet, ds: GraspDataset, workers: int = 0, precision: str = "fp32"
) -> tuple[np.ndarray, np.ndarray]:
    """Logits (float32; computed under bfloat16 autocast for ``precision`` ``bf16``) and
    labels of every example of ``ds``."""
    model.eval()
    logits, labels = [], []
    device = model.head.weight.device
    for batch in loader(ds, batch_size=64, workers=workers):
        with torch.autocast(device.type, dtype=torch.bfloat16, enabled=precision == "bf16"):
            logits.append(model(batch).float().cpu().numpy())
        labels.append(batch[F.LABEL].numpy())
    model.train()
    return np.concatenate(logits), np.concatenate(labels)
