"""Side-by-side pictures of an observation for people: front camera and both GelSights."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw


def tactile_difference(image: np.ndarray, background: np.ndarray, gain: float = 3.0) -> np.ndarray:
    """|image - background| scaled by ``gain`` for display (uint8)."""
    diff = np.abs(image.astype(np.int16) - background.astype(np.int16)).astype(np.float32)
    return np.clip(diff * gain, 0, 255).astype(np.uint8)


def _tile(img: np.ndarray, height: int, label: str) -> Image.Image:
    pil = Image.fromarray(img)
    pil = pil.resize((max(1, round(pil.width * height / pil.height)), height), Image.NEAREST)
    canvas = Image.new("RGB", (pil.width, height + 16), (255, 255, 255))
    canvas.paste(pil, (0, 16))
    ImageDraw.Draw(canvas).text((3, 2), label, fill=(0, 0, 0))
    return canvas


def side_by_side(images: list[tuple[np.ndarray, str]], height: int = 240) -> Image.Image:
    """Labelled images scaled to one height, left to right with 4 px gaps."""
    tiles = [_tile(img, height, label) for img, label in images]
    width = sum(t.width for t in tiles) + 4 * (len(tiles) - 1)
    out = Image.new("RGB", (width, tiles[0].height), (255, 255, 255))
    x = 0
    for t in tiles:
        out.paste(t, (x, 0))
        x += t.width + 4
    return out


def montage(obs: dict[str, np.ndarray], height: int = 240) -> np.ndarray:
    """One RGB image: front camera | left GelSight | right GelSight | both differences."""
    diffs = [tactile_difference(obs[f"tactile_{s}"], obs[f"tactile_{s}_background"])
             for s in ("left", "right")]  # fmt: skip
    return np.asarray(side_by_side([
        (obs["rgb"], "front camera"),
        (obs["tactile_left"], "GelSight left"),
        (obs["tactile_right"], "GelSight right"),
        (diffs[0], "left - background (x3)"),
        (diffs[1], "right - background (x3)"),
    ], height))  # fmt: skip
