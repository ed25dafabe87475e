"""HDF5 shards: written whole and finalized atomically, so a crash never corrupts one.

A shard is built in memory, written as ``shard-*.h5.tmp``, synced and renamed to
``shard-*.h5``; only names ending in ``.h5`` are ever read. A failed write (a full disk)
removes its ``.tmp``; a killed writer leaves at most a ``.tmp`` behind, which the next
collection run deletes and redoes.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import sys
from pathlib import Path
from typing import Any

import h5py
import numpy as np

import regrasp
from regrasp import fields as F
from regrasp import fileio
from regrasp.data.layout import LayoutError, check_layout
from regrasp.data.schema import (
    ALL_FIELDS,
    BRANCH_FIELDS,
    IMAGE_FIELDS,
    PRIVILEGED_FIELDS,
    READABLE_SCHEMA_VERSIONS,
    STRING_FIELDS,
    VECTOR_FIELDS,
    schema_version,
)
from regrasp.errors import RegraspError

SHARD_GLOB = "shard-*.h5"
BROKEN_SUFFIX = ".broken"  # a shard found corrupt on resume, kept aside (never read)
COLLECTION_FILE = "collection.json"  # the collection's config, beside its shards
COMPRESSION = {"compression": "gzip", "compression_opts": 4}


class DatasetError(RegraspError):
    """A dataset folder or shard that cannot be used; the message names the file."""


def shard_name(first_trial: int, n_trials: int) -> str:
    return f"shard-{first_trial:07d}-{n_trials:04d}.h5"


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_shard(path: Path, examples: list[dict[str, Any]], attrs: dict[str, Any]) -> int:
    """Write ``examples`` (dicts with every schema field) to ``path`` atomically; bytes."""
    if not examples:
        raise ValueError("a shard needs at least one example")
    missing = [f for f in ALL_FIELDS if f not in examples[0]]
    if missing:
        raise ValueError(f"examples lack the fields {missing}")
    n = len(examples)
    for name, length in STRING_FIELDS.items():  # checked before anything is written
        longest = max((str(e[name]) for e in examples), key=len)
        if len(longest.encode("ascii", "replace")) > length:
            raise DatasetError(f"{path}: {name} longer than {length} characters: {longest}")
    # Built in memory, then written by plain file I/O: a full disk raises one OSError (ENOSPC)
    # here, where HDF5 writing to a full disk crashed the process while closing the file.
    branched = F.BRANCH in examples[0]
    privileged = branched and all(name in examples[0] for name in PRIVILEGED_FIELDS)
    state_rows = _state_rows(examples) if branched else None
    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as f:
        f.attrs["schema_version"] = schema_version(branched, privileged)
        f.attrs["package_version"] = regrasp.__version__
        for key, value in attrs.items():
            f.attrs[key] = value if isinstance(value, str | int | float) else json.dumps(value)
        for name in IMAGE_FIELDS:
            data = np.stack([e[name] for e in examples]).astype(np.uint8)
            if branched:  # a shared state's images once: the other rows hold zeros
                data[state_rows != np.arange(n)] = 0
            f.create_dataset(name, data=data, chunks=(1, *data.shape[1:]), **COMPRESSION)
        if branched:
            f.create_dataset(F.BRANCH, data=np.asarray([e[F.BRANCH] for e in examples], np.int32))
            f.create_dataset(F.STATE_ROW, data=state_rows)
        stored = {**VECTOR_FIELDS, **(PRIVILEGED_FIELDS if privileged else {})}
        for name, (dtype, shape) in stored.items():
            data = np.asarray([e[name] for e in examples], dtype=dtype).reshape(n, *shape)
            f.create_dataset(name, data=data)
        for name, length in STRING_FIELDS.items():
            values = [str(e[name]).encode("ascii") for e in examples]
            f.create_dataset(name, data=np.array(values, dtype=f"S{length}"))
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(buffer.getbuffer())
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)
    return path.stat().st_size


def _state_rows(examples: list[dict[str, Any]]) -> np.ndarray:
    """Per example, the first row whose ``STATE_KEY`` it shares (its own row without one)."""
    first: dict[Any, int] = {}
    rows = np.arange(len(examples), dtype=np.int64)
    for i, e in enumerate(examples):
        key = e.get(F.STATE_KEY)
        if key is not None:
            rows[i] = first.setdefault(key, i)
    return rows


def state_row_of(f: h5py.File, row: int) -> int:
    """The row holding ``row``'s state images (itself in a shard without branches)."""
    return int(f[F.STATE_ROW][row]) if F.STATE_ROW in f else row


def list_shards(folder: Path) -> list[Path]:
    return sorted(Path(folder).glob(SHARD_GLOB))


def open_shard(path: Path) -> h5py.File:
    """Open a finalized shard read-only, checking its schema version and its layout
    (``data.layout``, small fields only); DatasetError names the file and the rule."""
    try:
        f = h5py.File(path, "r")
    except (OSError, ValueError) as exc:
        raise DatasetError(f"{path}: not a readable HDF5 shard ({exc})") from exc
    try:
        version = int(f.attrs.get("schema_version", -1))
        if version not in READABLE_SCHEMA_VERSIONS:
            raise DatasetError(
                f"{path}: schema version {version}, this regrasp reads versions "
                f"{', '.join(map(str, READABLE_SCHEMA_VERSIONS))}"
            )
        check_layout(f, version)
    except LayoutError as exc:
        f.close()
        raise DatasetError(f"{path}: {exc}") from exc
    except DatasetError:
        f.close()
        raise
    except Exception as exc:  # truncated files fail in many ways inside h5py
        f.close()
        raise DatasetError(f"{path}: corrupt shard ({exc})") from exc
    return f


def read_index(path: Path) -> dict[str, np.ndarray]:
    """The small per-example fields of a shard (no images), decoded."""
    with open_shard(path) as f:
        out = {name: f[name][:].astype(str) for name in STRING_FIELDS}
        out.update({name: f[name][:] for name in (F.TRIAL_ID, *F.LABELS)})
        n = len(out[F.TRIAL_ID])
        out[F.BRANCH] = f[F.BRANCH][:] if F.BRANCH in f else np.zeros(n, np.int32)
        # Read the last image chunk: a truncated file fails here rather than mid-training.
        try:
            for name in IMAGE_FIELDS:
                f[name][-1]
        except Exception as exc:
            raise DatasetError(f"{path}: corrupt shard ({exc})") from exc
    return out


def shard_trials(path: Path) -> tuple[int, int] | None:
    """(first, last) trial id from a shard's name, which survives a broken file."""
    parts = Path(path).name.split(".")[0].split("-")
    if len(parts) != 3 or not (parts[1].isdigit() and parts[2].isdigit()):
        return None
    first, n = int(parts[1]), int(parts[2])
    return first, first + n - 1


def verify_shard(path: Path) -> str | None:
    """Read every chunk of every field; None when the shard is whole, else one line naming
    the file, its trials and the first unreadable field and row."""
    trials = shard_trials(path)
    where = f"{path} (trials {trials[0]}-{trials[1]})" if trials else str(path)
    try:
        f = open_shard(path)
    except DatasetError as exc:
        return f"{where}: {exc}".replace(f"{path}: ", "", 1)
    with f:
        optional = (*BRANCH_FIELDS, *PRIVILEGED_FIELDS)
        for name in (*ALL_FIELDS, *(b for b in optional if b in f)):
            data = f[name]
            rows = range(data.shape[0]) if data.chunks else [slice(None)]
            for row in rows:
                try:
                    data[row]
                except Exception:  # a corrupt chunk fails inside HDF5's filters
                    at = "" if isinstance(row, slice) else f", row {row}"
                    return f"{where}: field {name}{at} is unreadable (corrupt data)"
    return None


def read_collection(root: Path) -> dict[str, Any]:
    """A dataset folder's collection metadata (schema, collection config, objects)."""
    path = Path(root) / COLLECTION_FILE
    if not path.is_file():
        raise DatasetError(f"{path}: no collection metadata (a `regrasp collect` folder?)")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: not valid JSON ({exc})") from exc


def dataset_fingerprint(roots: list[Path]) -> str:
    """Hash of the collection config and the shards' names and sizes of each folder, in order."""
    h = hashlib.sha256()
    for k, r in enumerate(roots):
        if k:
            h.update(b"\0next folder\0")
        meta = Path(r) / COLLECTION_FILE
        if meta.is_file():
            h.update(meta.read_bytes())
        for shard in list_shards(Path(r)):
            h.update(f"{shard.name}:{shard.stat().st_size}".encode())
    return h.hexdigest()


def prepare_dataset_folder(out: Path, meta: dict[str, Any], keys: tuple[str, ...]) -> set[int]:
    """Create or check a dataset folder written shard by shard (a collection, an import);
    return the trial ids its finished shards hold. ``meta`` is written as COLLECTION_FILE, or,
    once a shard is finished, checked against the one there on ``keys`` (another configuration
    is refused rather than mixed; a run that failed before its first shard leaves nothing to
    mix, and a corrected rerun replaces its metadata); leftover ``.tmp`` files are deleted;
    every chunk of every finished shard is read and a broken one quarantined (``*.broken``),
    so its trials are made again."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / COLLECTION_FILE
    finished = list_shards(out) or list(out.glob("shard-*" + BROKEN_SUFFIX))
    if path.exists() and finished:
        try:
            old = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise DatasetError(f"{path}: not valid JSON ({exc})") from exc
        for key in keys:
            if old.get(key) != meta[key]:
                what = key.replace("_", " ")
                raise DatasetError(
                    f"{out} was made with a different {what}; resume with the "
                    "same settings, or use a new folder"
                )
    else:  # new, or a run that failed before its first shard: nothing to mix with
        fileio.write_text(path, json.dumps(meta, indent=2))
    for stale in out.glob("shard-*.h5.tmp"):
        stale.unlink()
    done: set[int] = set()
    for shard in list_shards(out):
        problem = verify_shard(shard)
        if problem is not None:  # kept for inspection, out of the dataset; its trials redone
            shard.rename(shard.with_name(shard.name + BROKEN_SUFFIX))
            print(
                f"quarantined {problem}; renamed to {shard.name + BROKEN_SUFFIX}, its trials "
                "are made again",
                file=sys.stderr,
            )
            continue
        ids = read_index(shard)[F.TRIAL_ID]
        dup = done.intersection(ids.tolist())
        if dup:
            raise DatasetError(f"{shard}: trial ids {sorted(dup)[:5]} are also in another shard")
        done.update(int(i) for i in ids)
    return done
