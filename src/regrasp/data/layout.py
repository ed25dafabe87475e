"""The rules of a shard's layout (docs/dataset.md, "Shard schema"), checked from its small
fields alone: no image is read, so every open of a shard can afford it.

A shard's bytes can all read and still mean nothing: a field missing, of another dtype or
shape, one entry short, a ``state_row`` that points outside the shard or at a row that holds
no state's images. The reader would then train on zeros or fail mid-epoch; here it is one
line naming the rule.
"""

from __future__ import annotations

import json

import h5py
import numpy as np

from regrasp import fields as F
from regrasp.data.schema import (
    ALL_FIELDS,
    BRANCH_FIELDS,
    BRANCHED_SCHEMA_VERSION,
    IMAGE_FIELDS,
    KINDS,
    PRIVILEGED_FIELDS,
    SCHEMA_VERSION,
    STRING_FIELDS,
    VECTOR_FIELDS,
)


class LayoutError(ValueError):
    """A rule of the layout broken: the message says which, in one line (no file name)."""


def fields_of(version: int) -> dict[str, tuple[type, tuple[int, ...]]]:
    """The per-example numeric fields a shard of ``version`` has: (dtype, shape per row)."""
    return {
        **VECTOR_FIELDS,
        **(BRANCH_FIELDS if version >= BRANCHED_SCHEMA_VERSION else {}),
        **(PRIVILEGED_FIELDS if version >= SCHEMA_VERSION else {}),
    }


def check_layout(f: h5py.File, version: int) -> None:
    """Raise LayoutError at the first rule ``f`` (an open shard of schema ``version``)
    breaks: the fields and their dtypes and shapes, one entry per row, known kinds, 0/1
    labels, finite privileged fields (schema 5), and (schema 4, 5) branches in range and
    state rows where the layout puts a state's images."""
    numeric = fields_of(version)
    for name in (*ALL_FIELDS, *numeric):
        if name not in f:
            raise LayoutError(f"schema {version} needs the field {name!r}, which is missing")
    for name in IMAGE_FIELDS:
        d = f[name]
        if d.dtype != np.uint8 or d.ndim != 4 or d.shape[-1] != 3:
            raise LayoutError(
                f"field {name!r} must be uint8 (N, H, W, 3), is {d.dtype} {tuple(d.shape)}"
            )
    for name, (dtype, shape) in numeric.items():
        d = f[name]
        if d.dtype != np.dtype(dtype) or tuple(d.shape[1:]) != shape:
            want = f"{np.dtype(dtype)} (N{''.join(f', {s}' for s in shape)})"
            raise LayoutError(f"field {name!r} must be {want}, is {d.dtype} {tuple(d.shape)}")
    for name, length in STRING_FIELDS.items():
        d = f[name]
        if d.dtype.kind != "S" or d.dtype.itemsize != length or d.ndim != 1:
            raise LayoutError(f"field {name!r} must be S{length} (N,), is {d.dtype} {d.shape}")
    lengths = {name: f[name].shape[0] for name in (*ALL_FIELDS, *numeric)}
    n = lengths[F.TRIAL_ID]
    short = sorted(k for k, v in lengths.items() if v != n)
    if short:
        raise LayoutError(
            f"one entry per row: {F.TRIAL_ID!r} has {n}, "
            + ", ".join(f"{k!r} {lengths[k]}" for k in short)
        )
    kinds = f[F.KIND][:].astype(str)
    unknown = sorted(set(kinds.tolist()) - set(KINDS))
    if unknown:
        raise LayoutError(f"field 'kind' holds {unknown}, not one of {list(KINDS)}")
    for name in F.LABELS:
        if not np.isin(f[name][:], (0, 1)).all():
            raise LayoutError(f"field {name!r} must be 0 or 1 in every row")
    for name in PRIVILEGED_FIELDS if version >= SCHEMA_VERSION else ():
        bad = np.nonzero(~np.isfinite(f[name][:]).all(axis=1))[0]
        if bad.size:
            raise LayoutError(f"field {name!r}: row {bad[0]} is not finite")
    if F.STATE_ROW in f:
        _check_states(f, kinds, n)


def _check_states(f: h5py.File, kinds: np.ndarray, n: int) -> None:
    """Branches in 0..K-1 (K from the shard's collection config) and each row's state row: a
    row at or before it, holding its own images, of the same trial and kind."""
    branch = f[F.BRANCH][:] if F.BRANCH in f else np.zeros(n, np.int32)
    k = _branches(f)
    bad = np.nonzero((branch < 0) | (branch >= (k or np.iinfo(np.int64).max)))[0]
    if bad.size:
        top = f"0..{k - 1}" if k else "0 or more"
        raise LayoutError(f"field 'branch': row {bad[0]} is {branch[bad[0]]}, must be {top}")
    rows = f[F.STATE_ROW][:]
    outside = np.nonzero((rows < 0) | (rows >= n))[0]
    if outside.size:
        i = outside[0]
        raise LayoutError(
            f"field 'state_row': row {i} points to row {rows[i]}, outside the shard's {n} rows"
        )
    later = np.nonzero(rows > np.arange(n))[0]
    if later.size:
        i = later[0]
        raise LayoutError(
            f"field 'state_row': row {i} points to row {rows[i]}, after it (a state's "
            "images are at its first row)"
        )
    not_own = np.nonzero(rows[rows] != rows)[0]
    if not_own.size:
        i = not_own[0]
        raise LayoutError(
            f"field 'state_row': row {i} points to row {rows[i]}, which holds no state's images "
            f"(it points to row {rows[rows[i]]})"
        )
    trials = f[F.TRIAL_ID][:]
    other = np.nonzero((trials[rows] != trials) | (kinds[rows] != kinds))[0]
    if other.size:
        i = other[0]
        raise LayoutError(
            f"field 'state_row': row {i} ({kinds[i]} of trial {trials[i]}) points to row "
            f"{rows[i]} ({kinds[rows[i]]} of trial {trials[rows[i]]}), another state"
        )


def _branches(f: h5py.File) -> int | None:
    """K of the collection that wrote ``f`` (its ``collect_config`` attribute), else None."""
    raw = f.attrs.get("collect_config")
    try:
        k = json.loads(raw).get("branches") if isinstance(raw, str) else None
    except (json.JSONDecodeError, AttributeError):
        return None
    return k if isinstance(k, int) and not isinstance(k, bool) and k >= 1 else None
