"""Scoring candidate actions with a trained model: the state is encoded once per decision.

This is the point of an action-conditional model: with the first fusion layer split into a
state part and an action part, one decision costs one pass of the three image stacks plus,
per candidate, the action MLP and the fusion head. ``naive_probabilities`` runs the whole
network per candidate; tests check both give the same probabilities.
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from regrasp import fields as F
from regrasp.data.schema import IMAGE_FIELDS
from regrasp.model.config import resolve_precision
from regrasp.model.ensemble import Ensemble, members_of
from regrasp.model.network import VisuoTactileNet


def _one(state: dict) -> dict:
    """The state's images and pose as a batch of one (an observation or a dataset item: other
    keys are ignored; the batch axis is added to unbatched arrays or tensors)."""
    out = {}
    for key in IMAGE_FIELDS:
        value = state[key]
        t = torch.as_tensor(np.asarray(value)) if not torch.is_tensor(value) else value
        out[key] = t if t.ndim == 4 else t.unsqueeze(0)
    if F.POSE in state:  # read by a half_turn model (model.symmetry)
        out[F.POSE] = torch.as_tensor(np.asarray(state[F.POSE], dtype=np.float32)).reshape(1, 4)
    return out


class FastScorer:
    """Calibrated success probabilities of many action vectors for one state, for a model or
    an ensemble (``model.ensemble``: every member scores the candidates, in one call).

    ``precision`` (``regrasp.model.config.PRECISIONS``): ``fp32``, ``bf16`` (a bfloat16,
    channels-last copy of each network computes the logits; Platt scaling and the returned
    probabilities stay float32) or ``auto`` (bf16 where the CPU has native bfloat16)."""

    def __init__(
        self, model: VisuoTactileNet | Ensemble, chunk: int = 8192, precision: str = "fp32"
    ):
        self.model = model.eval()
        self.members = members_of(model)
        self.ensemble = isinstance(model, Ensemble)
        self.chunk = chunk
        self.precision = resolve_precision(precision)
        for m in self.members:
            m.remember_images(False)  # a planner sees each state once: nothing to remember
        self.compute = self.members
        if self.precision == "bf16":
            self.compute = [
                copy.deepcopy(m).to(torch.bfloat16).to(memory_format=torch.channels_last).eval()
                for m in self.members
            ]

    @torch.no_grad()
    def encode(self, state: dict) -> torch.Tensor:
        """The state's share of the first fusion layer: (1, H), or (K, 1, H) for K members."""
        one = _one(state)
        encoded = [c.encode_state(one) for c in self.compute]
        return torch.stack(encoded) if self.ensemble else encoded[0]

    @torch.no_grad()
    def member_probabilities(self, state: dict | torch.Tensor, vectors: np.ndarray) -> np.ndarray:
        """(K, N): each member's calibrated probabilities (K = 1 for a single model).
        ``state``: an observation dict (images as in the dataset) or an encode() result."""
        s = state if torch.is_tensor(state) else self.encode(state)
        states = s if self.ensemble else s.unsqueeze(0)
        v = torch.as_tensor(vectors, dtype=torch.float32)
        out = []
        for member, compute, s_k in zip(self.members, self.compute, states, strict=True):
            a, b = member.platt.float()
            out.append(
                torch.cat(
                    [
                        torch.sigmoid(a * compute.score(s_k, v[i : i + self.chunk]) + b)
                        for i in range(0, len(v), self.chunk)
                    ]
                )
            )
        return torch.stack(out).cpu().numpy()

    def probabilities(self, state: dict | torch.Tensor, vectors: np.ndarray) -> np.ndarray:
        """(N,): the calibrated probabilities (an ensemble's: the members' mean)."""
        return self.member_probabilities(state, vectors).mean(axis=0)


@torch.no_grad()
def naive_probabilities(
    model: VisuoTactileNet, state: dict, vectors: np.ndarray, batch: int = 64
) -> np.ndarray:
    """The whole network per candidate (images repeated): the slow reference."""
    model.eval()
    one = _one(state)
    a, b = model.platt
    out = []
    for i in range(0, len(vectors), batch):
        v = torch.as_tensor(vectors[i : i + batch], dtype=torch.float32)
        rep = {k: t.expand(len(v), *t.shape[1:]) for k, t in one.items()}
        out.append(torch.sigmoid(a * model(dict(rep, action_vector=v)) + b))
    return torch.cat(out).numpy()
