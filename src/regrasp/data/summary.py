"""What a dataset folder holds (`regrasp dataset info`) and a picture of it (`dataset show`)."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from regrasp import fields as F
from regrasp import fileio
from regrasp.data.schema import KINDS, NO_ACTION_KINDS, TRIAL_KINDS
from regrasp.data.shards import (
    BROKEN_SUFFIX,
    COLLECTION_FILE,
    DatasetError,
    list_shards,
    open_shard,
    read_collection,
    read_index,
    verify_shard,
)
from regrasp.errors import ConfigError
from regrasp.sim.montage import tactile_change


def _ranges(ids: list[int]) -> list[str]:
    """[3, 4, 5, 9] -> ["3-5", "9"]."""
    out: list[list[int]] = []
    for i in sorted(ids):
        if out and i == out[-1][1] + 1:
            out[-1][1] = i
        else:
            out.append([i, i])
    return [f"{a}-{b}" if a != b else str(a) for a, b in out]


def _read_indexes(shards: list[Path], problems: list[str]):
    """(kind counts, trial id -> (object, [(label_sim, label_tactile) of each branch]), trial
    id -> shard name, examples, examples whose two labels agree) from the shards' indexes; a
    trial found in two shards is added to ``problems``, and so is a shard that cannot be
    read (left out of the counts) unless a problem already names it."""
    kinds, trials, owner = Counter(), {}, {}
    n = agree_examples = 0
    for shard in shards:
        try:
            idx = read_index(shard)
        except DatasetError as exc:
            if not any(str(shard) in p for p in problems):
                problems.append(str(exc))
            continue
        for t in set(idx[F.TRIAL_ID].tolist()):
            if t in owner:
                problems.append(
                    f"trial {t} is in both {owner[t]} and {shard.name} (a copied shard?)"
                )
            owner[int(t)] = shard.name
        n += len(idx[F.KIND])
        kinds.update(idx[F.KIND].tolist())
        agree_examples += int((idx[F.LABEL_SIM] == idx[F.LABEL_TACTILE]).sum())
        grasp = np.isin(idx[F.KIND], TRIAL_KINDS)  # one example per trial: its outcome
        columns = (F.TRIAL_ID, F.OBJECT_NAME, F.LABEL_SIM, F.LABEL_TACTILE)
        for t, name, y, yt in zip(*(idx[c][grasp] for c in columns), strict=True):
            trials.setdefault(int(t), (str(name), []))[1].append((int(y), int(yt)))
    return kinds, trials, owner, n, agree_examples


def summarize(root: str | Path, verify: bool = False) -> dict[str, Any]:
    """Counts per object and kind, trial success rate, tactile-label agreement, bytes; and
    what is wrong: trial ids in two shards, trials missing below the highest one (a removed
    shard), quarantined shards, and with ``verify`` every chunk read (``problems``)."""
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: no such dataset folder")
    shards = list_shards(root)
    if not shards:
        raise DatasetError(f"{root}: no finalized shard-*.h5 files")
    problems = [p for p in map(verify_shard, shards) if p] if verify else []
    kinds, trials, owner, n, agree_examples = _read_indexes(shards, problems)
    objects = Counter(name for name, _ in trials.values())
    labels = [label for _, branch_labels in trials.values() for label in branch_labels]
    successes = sum(y for y, _ in labels)
    agree = sum(y == yt for y, yt in labels)
    total_bytes = sum(p.stat().st_size for p in shards)
    meta = {}
    if (root / COLLECTION_FILE).is_file():
        try:
            meta = read_collection(root)
        except DatasetError as exc:  # reported, the shards still summarised
            problems.append(str(exc))
    return {
        "root": str(root),
        "source": meta.get("source", "simulation"),
        "examples": n,
        "trials": len(trials),  # states: one first grasp each
        "branches": len(labels),  # labelled regrasps: one a trial, K with --branches K
        "examples_per_trial": n / max(1, len(trials)),
        "objects": dict(sorted(objects.items())),
        "per_kind": {k: kinds.get(k, 0) for k in KINDS},
        "success_rate": successes / max(1, len(labels)),
        "label_agreement": agree / max(1, len(labels)),
        "label_agreement_examples": agree_examples / max(1, n),
        "bytes": total_bytes,
        "bytes_per_example": total_bytes / max(1, n),
        "shards": len(shards),
        "missing_trials": _ranges(sorted(set(range(max(owner) + 1)) - set(owner))),
        "quarantined": sorted(p.name for p in root.glob("shard-*" + BROKEN_SUFFIX)),
        "verified": verify,
        "problems": problems,
    }


def format_summary(s: dict[str, Any]) -> str:
    judge = (
        "the simulator"
        if s.get("source", "simulation") == "simulation"
        else (f"the {s['source']} dataset's labels")
    )
    lines = [
        f"{s['root']}: {s['examples']} examples from {s['trials']} trials "
        f"({s['examples_per_trial']:.2f} per trial; the paper: 18,070 from 6,450 = 2.80), "
        f"{s['shards']} shards, {s['bytes'] / 2**20:.1f} MiB ({s['bytes_per_example'] / 1024:.0f}"
        " KiB/example)",
        f"success rate {s['success_rate']:.1%} of trials (the paper's chance level: 62.8%); "
        f"tactile label agrees with {judge} on {s['label_agreement']:.1%} of trials",
        "per kind: " + ", ".join(f"{k} {v}" for k, v in s["per_kind"].items()),
        f"trials per object ({len(s['objects'])} objects):",
    ]
    if s.get("branches", s["trials"]) != s["trials"]:
        lines.insert(
            1,
            f"{s['trials']} state{'' if s['trials'] == 1 else 's'}, {s['branches']} "
            "labelled regrasps "
            f"({s['branches'] / s['trials']:.1f} branches per state; success and "
            "agreement below are of the regrasps)",
        )
    lines += [f"  {name:<24} {count}" for name, count in s["objects"].items()]
    if s["missing_trials"]:
        lines.append(
            f"missing trials {', '.join(s['missing_trials'])} (a removed shard? the "
            "same `regrasp collect` command collects them again)"
        )
    if s["quarantined"]:
        lines.append(f"quarantined (found corrupt, not read): {', '.join(s['quarantined'])}")
    lines += [f"problem: {p}" for p in s["problems"]]
    if s["verified"] and not s["problems"]:
        lines.append("verified: every chunk of every shard reads")
    return "\n".join(lines)


def _pick(root: Path, n: int, seed: int) -> list[tuple[Path, int]]:
    """Up to n examples, half successes and half failures where there are enough."""
    rows = []
    for shard in list_shards(root):
        idx = read_index(shard)
        rows += [(shard, r, int(y)) for r, y in enumerate(idx[F.LABEL_SIM])]
    if not rows:
        raise DatasetError(f"{root}: no finalized shard-*.h5 files")
    rng = np.random.default_rng(seed)
    by_label = {y: [row for row in rows if row[2] == y] for y in (0, 1)}
    chosen: list[tuple[Path, int]] = []
    for y in (1, 0):
        group = by_label[y]
        take = min(len(group), max(n // 2, n - len(by_label[1 - y])))
        chosen += [(group[i][0], group[i][1]) for i in rng.permutation(len(group))[:take]]
    return chosen[:n]


def render_grid(root: str | Path, out: str | Path, n: int = 12, seed: int = 0) -> Path:
    """PNG grid: per example the front image, both tactile differences, action and label."""
    root, out = Path(root), Path(out)
    if out.suffix.lower() != ".png":
        raise ConfigError("out", f"must be a .png file, got {out}")
    tiles = []
    for shard, r in _pick(root, n, seed):
        with open_shard(shard) as f:
            # a branch stores no images of its own: they are its state's row's
            images_at = int(f[F.STATE_ROW][r]) if F.STATE_ROW in f else r
            ex = {k: f[k][images_at] for k in F.IMAGE_FIELDS}
            ex |= {
                k: f[k][r]
                for k in (
                    F.ACTION,
                    F.LABEL_SIM,
                    F.KIND,
                    F.OBJECT_NAME,
                    F.FORCE_BEFORE,
                    F.FORCE_AFTER,
                )
            }
        tiles.append(_tile(ex))
    cols = min(3, len(tiles))
    rows = math.ceil(len(tiles) / cols)
    w, h = tiles[0].size
    grid = Image.new("RGB", (cols * w, rows * h), (255, 255, 255))
    for i, tile in enumerate(tiles):
        grid.paste(tile, ((i % cols) * w, (i // cols) * h))
    out.parent.mkdir(parents=True, exist_ok=True)
    fileio.save_png(out, grid)
    return out


def _tile(ex: dict[str, Any]) -> Image.Image:
    size = 120
    front = Image.fromarray(ex[F.RGB]).resize((size, size))
    diffs = [
        Image.fromarray(tactile_change(*F.state_images(ex, s))).resize((size * 4 // 3, size))
        for s in F.SIDES
    ]
    tile = Image.new("RGB", (size + 2 * (size * 4 // 3) + 12, size + 46), (255, 255, 255))
    x = 2
    for img in [front, *diffs]:
        tile.paste(img, (x, 2))
        x += img.width + 4
    a = ex[F.ACTION]
    ok = bool(ex[F.LABEL_SIM])
    draw = ImageDraw.Draw(tile)
    kind = ex[F.KIND].decode()
    if kind in NO_ACTION_KINDS:
        forces, motion = "", "recorded grasp, as it was: no action"
    else:
        forces = f"  {ex[F.FORCE_BEFORE]:.1f} -> {ex[F.FORCE_AFTER]:.1f} N"
        motion = (
            f"move {a[0] * 100:+.1f} {a[1] * 100:+.1f} {a[2] * 100:+.1f} cm, "
            f"turn {math.degrees(a[3]):+.0f} deg"
        )
    draw.text((4, size + 5), f"{ex[F.OBJECT_NAME].decode()}  [{kind}]{forces}", fill=(0, 0, 0))
    draw.text((4, size + 19), motion, fill=(0, 0, 0))
    draw.text((4, size + 32), "HELD" if ok else "DROPPED", fill=(0, 128, 0) if ok else (200, 0, 0))
    return tile
