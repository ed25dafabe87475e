"""Learning which regrasp of a state is better: state-grouped batches and a pairwise term.

Counterfactual data (``collect --branches K``) hold K labelled regrasps per saved state. The
paper's cross-entropy sees each example alone; the within-state term compares the branches
of one state that share a batch, RankNet's pairwise logistic loss (Burges et al., ICML 2005)
on every pair whose outcomes differ, in the spirit of Kappler, Schaal and Bohg's "top grasp
hypothesis" loss (ICRA 2016): mean softplus(z_failed - z_held) over those pairs. It is zero
for a model that orders every such pair by a wide margin and needs no calibration (Platt
scaling after training sets the probabilities).

A state's group is its ``grasp`` examples (one per branch, the same images) or its
``release`` examples; ``hold`` examples each have a state of their own. Splits are by trial,
so a state's branches never straddle two splits (``data.splits``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
import torch.nn.functional as nnf

from regrasp import fields as F
from regrasp.data.dataset import GraspDataset
from regrasp.errors import ConfigError
from regrasp.train.batching import CachedExamples

GROUPED_KINDS = ("grasp", "release")  # kinds whose examples of one trial share their state


def state_groups(ds: GraspDataset | CachedExamples) -> np.ndarray:
    """One integer per example: equal for the branches of one state (same trial, same grouped
    kind), unique otherwise. Unbranched data give every example a group of its own."""
    if isinstance(ds, CachedExamples):
        ds = ds.ds
    keys = ds.trial_keys()
    kinds = ds.row_kinds
    grouped = np.isin(kinds, GROUPED_KINDS)
    kind_code = np.searchsorted(np.array(GROUPED_KINDS), kinds).clip(0, len(GROUPED_KINDS) - 1)
    joint = np.stack([keys, np.where(grouped, kind_code, -1)], axis=1)
    _, ids = np.unique(joint, axis=0, return_inverse=True)
    ids = ids.reshape(-1).astype(np.int64)
    alone = ids.max(initial=-1) + 1 + np.arange(len(ids))
    return np.where(grouped, ids, alone)


def check_groups(groups: np.ndarray, group_size: int, batch_size: int) -> None:
    """Refuse a ranking run that could never form a pair, or whose batches split unevenly."""
    if group_size < 2:
        raise ConfigError("rank_group", f"must be at least 2 branches, got {group_size}")
    if batch_size % group_size:
        raise ConfigError(
            "rank_group", f"must divide the batch size {batch_size}, got {group_size}"
        )
    if not len(groups) or np.bincount(groups).max() < 2:
        raise ConfigError(
            "rank_weight",
            "needs states with several labelled regrasps (data from `regrasp collect "
            "--branches K`, K >= 2); these data have one regrasp per state",
        )


class StateBatches(torch.utils.data.Sampler):
    """Batches of ``batch_size`` examples made of ``batch_size // group_size`` units: a unit is
    up to ``group_size`` branches of one state, or ``group_size`` examples without branches.
    Every example appears once per epoch; epoch e's units are drawn from
    ``default_rng([seed, e])``, so batch i is a function of (seed, i): resumable. Rank r of W
    takes the units of batch (i * W + r) at iteration i, as ``IterationBatches`` does."""

    def __init__(
        self,
        groups: np.ndarray,
        batch_size: int,
        group_size: int,
        seed: int,
        start: int,
        end: int,
        rank: int = 0,
        world: int = 1,
    ):
        self.groups, self.g, self.per = np.asarray(groups), group_size, batch_size // group_size
        self.seed, self.start, self.end, self.rank, self.world = seed, start, end, rank, world
        order = np.argsort(self.groups, kind="stable")
        _, first, counts = np.unique(self.groups[order], return_index=True, return_counts=True)
        members = np.split(order, first[1:])
        self._many = [m for m, c in zip(members, counts, strict=True) if c > 1]
        self._single = np.concatenate(
            [m for m, c in zip(members, counts, strict=True) if c == 1] or [[]]
        )
        self.n_units = sum(-(-len(m) // self.g) for m in self._many) + -(
            -len(self._single) // self.g
        )

    def __len__(self) -> int:
        return max(0, self.end - self.start)

    def epoch_units(self, e: int) -> list[np.ndarray]:
        """Epoch ``e``'s units, in the order the batches take them."""
        rng = np.random.default_rng([self.seed, e])
        units = []
        for rows in [*self._many, self._single]:
            rows = rng.permutation(rows).astype(np.int64)
            units += [rows[i : i + self.g] for i in range(0, len(rows), self.g)]
        return [units[i] for i in rng.permutation(len(units))]

    def __iter__(self):
        cache: dict[int, list[np.ndarray]] = {}
        for it in range(self.start, self.end):
            first = (it * self.world + self.rank) * self.per
            batch: list[int] = []
            for u in range(first, first + self.per):
                e = u // self.n_units
                if e not in cache:
                    cache = {e: self.epoch_units(e)}
                batch += cache[e][u % self.n_units].tolist()
            yield batch


class GroupedExamples(torch.utils.data.Dataset):
    """``ds``'s items with their state group (``F.STATE_GROUP``), for the pairwise term."""

    def __init__(self, ds: torch.utils.data.Dataset, groups: np.ndarray):
        self.ds, self.groups = ds, groups

    def __len__(self) -> int:
        return len(self.ds)

    def __getitem__(self, i: int) -> dict[str, Any]:
        return {**self.ds[i], F.STATE_GROUP: torch.tensor(int(self.groups[i]))}


def within_state_rank_loss(
    logits: torch.Tensor, labels: torch.Tensor, groups: torch.Tensor
) -> torch.Tensor:
    """Mean softplus(z_j - z_i) over the batch's pairs (i, j) of one state with i held and j
    not; 0 (with a gradient of zeros) when the batch has no such pair."""
    same = groups[:, None] == groups[None, :]
    better = (labels[:, None] > 0.5) & (labels[None, :] < 0.5)
    pairs = same & better
    if not pairs.any():
        return logits.sum() * 0.0
    margins = logits[:, None] - logits[None, :]
    return nnf.softplus(-margins[pairs]).mean()


def within_state_auc(
    logits: np.ndarray, labels: np.ndarray, groups: np.ndarray
) -> tuple[float, int]:
    """(The fraction of a state's (held, not held) branch pairs that the logits order right,
    ties counting half; the number of such pairs). NaN with no pair: unbranched data."""
    right, pairs = 0.0, 0
    order = np.argsort(groups, kind="stable")
    _, first = np.unique(groups[order], return_index=True)
    for rows in np.split(order, first[1:]):
        held, dropped = logits[rows][labels[rows] > 0.5], logits[rows][labels[rows] < 0.5]
        if len(held) and len(dropped):
            diff = held[:, None] - dropped[None, :]
            right += float((diff > 0).sum() + 0.5 * (diff == 0).sum())
            pairs += diff.size
    return (right / pairs if pairs else float("nan")), pairs
