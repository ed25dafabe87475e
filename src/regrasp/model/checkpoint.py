"""Checkpoints: model, optimizer, schedule, iteration, configs, dataset fingerprint, and the
simulation config the training data was collected with.

Everything is stored as tensors, numbers and strings so that loading can use
``torch.load(weights_only=True)``: a checkpoint can never run code. Normalisation statistics
and the Platt parameters are model buffers, so they are inside the model's state.
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path
from typing import Any

import torch

from regrasp import fileio
from regrasp.data.schema import READABLE_SCHEMA_VERSIONS, SCHEMA_VERSION
from regrasp.errors import RegraspError, first_line
from regrasp.model import teacher
from regrasp.model.config import ModelConfig
from regrasp.model.ensemble import Ensemble
from regrasp.model.network import VisuoTactileNet
from regrasp.model.safe_load import load_tensors
from regrasp.model.teacher import TreeTeacher
from regrasp.sim.config import SimConfig

CHECKPOINT_VERSION = 1
DIGESTS = "tensor_sha256"  # per member: tensor name -> SHA-256 of its bytes (checked at load)


CHECKPOINT_FILE = "checkpoint.pt"  # inside a training run's folder


class CheckpointError(RegraspError):
    """A checkpoint that cannot be used here; the message names the file and the reason."""


def checkpoint_path(path: str | Path) -> Path:
    """A checkpoint file, given it or the training folder that holds it."""
    path = Path(path)
    return path / CHECKPOINT_FILE if path.is_dir() else path


def checkpoint_sha256(path: str | Path) -> str:
    """SHA-256 of a checkpoint's bytes (an on-policy dataset is tied to one model)."""
    path = checkpoint_path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint")
    return fileio.file_sha256(path)


def save_checkpoint(
    path: Path,
    *,
    model: VisuoTactileNet,
    variant: str,
    preset: str,
    iteration: int,
    train_config: dict,
    dataset: str,
    optimizer: torch.optim.Optimizer | None = None,
    scheduler: Any = None,
    extra: dict | None = None,
    sim_config: dict | None = None,
    schema_version: int = SCHEMA_VERSION,
) -> None:
    """Write atomically (temporary file, then rename). ``sim_config``: the ``SimConfig.to_dict``
    of the world the training data came from; ``schema_version``: that data's schema."""
    payload = {
        "checkpoint_version": CHECKPOINT_VERSION,
        "schema_version": int(schema_version),
        "variant": variant,
        "preset": preset,
        "model_config": json.dumps(model.cfg.to_dict()),
        "train_config": json.dumps(train_config),
        "dataset_fingerprint": dataset,
        "iteration": int(iteration),
        "model": model.state_dict(),
        DIGESTS: [tensor_digests(model.state_dict())],
        "optimizer": optimizer.state_dict() if optimizer is not None else {},
        "scheduler": scheduler.state_dict() if scheduler is not None else {},
        "extra": json.dumps(extra or {}),
        "sim_config": json.dumps(sim_config),
    }
    _write(path, payload)


def save_ensemble(path: Path, member_paths: list[Path], extra: dict | None = None) -> None:
    """One checkpoint holding the trained members at ``member_paths`` (same variant, preset,
    model config, dataset and world); its ``train_config`` is member 0's."""
    members = [load_checkpoint(p) for p in member_paths]
    first = members[0]
    for key in ("variant", "preset", "model_config", "dataset_fingerprint", "sim_config"):
        if any(m[key] != first[key] for m in members):
            raise CheckpointError(f"{member_paths[0].parent}: ensemble members differ in {key}")
    payload = {
        "checkpoint_version": CHECKPOINT_VERSION,
        "schema_version": max(int(m["schema_version"]) for m in members),
        "variant": first["variant"],
        "preset": first["preset"],
        "model_config": json.dumps(first["model_config"]),
        "train_config": json.dumps(first["train_config"]),
        "dataset_fingerprint": first["dataset_fingerprint"],
        "iteration": first["iteration"],
        "members": [m["model"] for m in members],
        DIGESTS: [tensor_digests(m["model"]) for m in members],
        "optimizer": {},
        "scheduler": {},
        "extra": json.dumps({**(extra or {}), "members": [str(p) for p in member_paths]}),
        "sim_config": json.dumps(first["sim_config"]),
    }
    _write(path, payload)


def save_teacher(path: Path, model: TreeTeacher, cfg: teacher.TeacherConfig, **meta) -> None:
    """A privileged teacher's checkpoint (``model.teacher``), in the same format: its trees'
    arrays as the model, checksummed. ``meta`` gives ``dataset`` (the data's fingerprint),
    ``sim_config``, ``schema_version`` and ``extra``."""
    state = model.state()
    payload = {
        "checkpoint_version": CHECKPOINT_VERSION,
        "schema_version": int(meta["schema_version"]),
        "variant": teacher.VARIANT,
        "preset": teacher.PRESET,
        "model_config": json.dumps(cfg.to_dict()),
        "train_config": json.dumps({"features": list(teacher.FEATURE_NAMES)}),
        "dataset_fingerprint": meta["dataset"],
        "iteration": len(model.roots),
        "model": state,
        DIGESTS: [tensor_digests(state)],
        "optimizer": {},
        "scheduler": {},
        "extra": json.dumps(meta.get("extra") or {}),
        "sim_config": json.dumps(meta.get("sim_config")),
    }
    _write(path, payload)


def _write(path: Path, payload: dict) -> None:
    """Write a checkpoint's payload atomically (temporary file, then rename). Serialised in
    memory, written by plain file I/O: a full disk is an OSError (ENOSPC) naming the file,
    where torch.save's own writer says "basic_ios::clear: iostream error"."""
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    fileio.replace_atomically(path, lambda tmp: Path(tmp).write_bytes(buffer.getbuffer()))


def tensor_digests(state: dict[str, torch.Tensor]) -> dict[str, str]:
    """SHA-256 of each tensor's bytes: a flipped or overwritten byte in a checkpoint that
    still unpickles is found at load, and named."""
    out = {}
    for name, t in state.items():
        raw = t.detach().cpu().contiguous().reshape(-1).view(torch.uint8).numpy()
        out[name] = hashlib.sha256(raw.tobytes()).hexdigest()
    return out


def _check_states(ckpt: dict[str, Any], path: Path) -> None:
    """Every member's tensors: their recorded checksums (checkpoints from before they were
    recorded have none) and finiteness. The error names the member and the tensor."""
    states = ckpt["members"] if "members" in ckpt else [ckpt.get("model")]
    digests = ckpt.get(DIGESTS) or [None] * len(states)
    if len(digests) != len(states):
        raise CheckpointError(f"{path}: {len(states)} models but {len(digests)} checksum sets")
    for i, (state, digest) in enumerate(zip(states, digests, strict=True)):
        who = f"{path}: member {i}" if "members" in ckpt else str(path)
        if not isinstance(state, dict) or not all(
            isinstance(t, torch.Tensor) for t in state.values()
        ):
            raise CheckpointError(f"{who}: holds no model weights")
        if digest is not None:
            if set(digest) != set(state):
                missing = sorted(set(digest) ^ set(state))[:3]
                raise CheckpointError(f"{who}: tensors missing or added: {missing}")
            for name, want in digest.items():
                if tensor_digests({name: state[name]})[name] != want:
                    raise CheckpointError(
                        f"{who}: tensor {name!r} fails its checksum (the file was altered)"
                    )
        for name, t in state.items():
            if t.is_floating_point() and not bool(torch.isfinite(t).all()):
                raise CheckpointError(f"{who}: tensor {name!r} holds NaN or infinite values")


def load_checkpoint(path: str | Path, variant: str | None = None) -> dict[str, Any]:
    """Read a checkpoint safely and check it; ``variant`` must match when given."""
    path = checkpoint_path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint")
    ckpt = load_tensors(path, "regrasp checkpoint", CheckpointError)
    if not isinstance(ckpt, dict) or "checkpoint_version" not in ckpt:
        raise CheckpointError(f"{path}: not a regrasp checkpoint")
    if ckpt["checkpoint_version"] != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{path}: checkpoint version {ckpt['checkpoint_version']}, "
            f"this regrasp reads {CHECKPOINT_VERSION}"
        )
    if ckpt.get("schema_version") not in READABLE_SCHEMA_VERSIONS:
        raise CheckpointError(
            f"{path}: trained on dataset schema {ckpt.get('schema_version')}, "
            f"this regrasp reads {READABLE_SCHEMA_VERSIONS}"
        )
    if not isinstance(ckpt.get("variant"), str) or not isinstance(ckpt.get("preset"), str):
        raise CheckpointError(f"{path}: its metadata is damaged (no variant or preset)")
    if variant is not None and ckpt["variant"] != variant:
        raise CheckpointError(f"{path}: a '{ckpt['variant']}' model, not '{variant}'")
    _check_states(ckpt, path)
    try:
        for key in ("model_config", "train_config", "extra"):
            ckpt[key] = json.loads(ckpt[key])
        ckpt["sim_config"] = json.loads(ckpt.get("sim_config", "null"))  # older: none
        if ckpt["variant"] == teacher.VARIANT:
            teacher.TeacherConfig(**ckpt["model_config"])
            if ckpt["train_config"].get("features") != list(teacher.FEATURE_NAMES):
                raise ValueError("a teacher of other features than this regrasp computes")
        else:
            ModelConfig(**ckpt["model_config"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path}: its metadata is damaged ({first_line(exc)})") from exc
    ckpt["path"] = str(path)
    return ckpt


def sim_config_of(ckpt: dict[str, Any]) -> SimConfig | None:
    """The simulation the model's training data was collected in (None when not recorded)."""
    d = ckpt.get("sim_config")
    return None if d is None else SimConfig.from_dict(d)


def model_from_checkpoint(ckpt: dict[str, Any]) -> VisuoTactileNet | Ensemble | TreeTeacher:
    """The trained model (eval mode), with its normalisation and calibration; an
    ``Ensemble`` for an ensemble checkpoint (``save_ensemble``); a privileged teacher's
    trees (``model.teacher``)."""
    if ckpt["variant"] == teacher.VARIANT:
        try:
            return teacher.TreeTeacher.from_state(ckpt["model"])
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise CheckpointError(
                f"{ckpt.get('path', 'checkpoint')}: its trees are damaged ({first_line(exc)})"
            ) from exc
    states = ckpt["members"] if "members" in ckpt else [ckpt["model"]]
    models = []
    for i, state in enumerate(states):
        model = VisuoTactileNet(ModelConfig(**ckpt["model_config"]))
        try:
            model.load_state_dict(state)
        except (RuntimeError, KeyError, TypeError) as exc:  # a cut tensor, a missing key
            who = f"member {i}" if "members" in ckpt else "its weights"
            raise CheckpointError(
                f"{ckpt.get('path', 'checkpoint')}: {who} do not fit the model ({first_line(exc)})"
            ) from exc
        models.append(model.eval())
    return Ensemble(models).eval() if "members" in ckpt else models[0]


def single_model(ckpt: dict[str, Any], what: str) -> VisuoTactileNet:
    """``model_from_checkpoint`` for uses that take one network; an ensemble is refused in
    one line naming ``what`` and where its members are."""
    if ckpt["variant"] == teacher.VARIANT:
        raise CheckpointError(
            f"{ckpt['path']}: a privileged teacher; {what} takes a network trained on images"
        )
    if "members" in ckpt:
        raise CheckpointError(
            f"{ckpt['path']}: an ensemble; {what} takes one model (its "
            f"members: {ckpt['extra'].get('members', [])[:1]} ...)"
        )
    return model_from_checkpoint(ckpt)
