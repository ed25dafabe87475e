"""An ensemble of f(s, a) models: members of one configuration, each with its own
normalisation and Platt scaling (``train.ensemble`` trains each on a bootstrap sample of the
training objects and calibrates it on the objects it never drew). Its prediction is the mean
of the members' calibrated probabilities; their spread is what the pessimistic objective
penalises (``plan.objectives``)."""

from __future__ import annotations

import torch
from torch import nn

from regrasp.errors import RegraspError
from regrasp.model.network import VisuoTactileNet


class Ensemble(nn.Module):
    def __init__(self, members: list[VisuoTactileNet]):
        super().__init__()
        if len(members) < 2:
            raise RegraspError(f"an ensemble needs at least 2 members, got {len(members)}")
        if any(m.cfg != members[0].cfg for m in members):
            raise RegraspError("ensemble members must share one model config")
        self.members = nn.ModuleList(members)
        self.cfg = members[0].cfg

    def __len__(self) -> int:
        return len(self.members)

    @torch.no_grad()
    def member_proba(self, batch: dict) -> torch.Tensor:
        """(K, B): each member's calibrated success probabilities."""
        return torch.stack([m.predict_proba(batch) for m in self.members])

    @torch.no_grad()
    def predict_proba(self, batch: dict) -> torch.Tensor:
        return self.member_proba(batch).mean(0)


def members_of(model: VisuoTactileNet | Ensemble) -> list[VisuoTactileNet]:
    """The networks a prediction averages: the ensemble's members, or the model itself."""
    return list(model.members) if isinstance(model, Ensemble) else [model]
