"""Side-by-side pictures of an observation for people: front camera and both GelSights."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from regrasp import fields as F

# A contact changes the simulated GelSight image by a few to a few tens of grey levels (the
# demo's data: 99th percentile of a hold's |change| 8-25 levels), so the paper's x3 leaves
# it nearly black; x8 puts 32 levels of change at white. Every picture says its gain.
DISPLAY_GAIN = 8.0
CHANGE_LABEL = f"|change from contact-free| x{DISPLAY_GAIN:g}"


def tactile_change(
    image: np.ndarray, background: np.ndarray, gain: float = DISPLAY_GAIN
) -> np.ndarray:
    """A GelSight image's change from its pre-contact frame for display: |difference| x
    ``gain`` (uint8, clipped at white)."""
    diff = np.abs(F.tactile_difference(image, background)).astype(np.float32)
    return np.clip(diff * gain, 0, 255).astype(np.uint8)


def state_tiles(state: dict, tactile: str = "difference") -> list[tuple[np.ndarray, str]]:
    """(image, label) of the front camera and both GelSights of an observation or a dataset
    item (numpy arrays), the GelSights as their change (``CHANGE_LABEL``) or, with
    ``tactile="raw"``, as rendered."""
    tiles = [(np.asarray(state[F.RGB]), "front camera")]
    for side in F.SIDES:
        image, background = (np.asarray(v) for v in F.state_images(state, side))
        if tactile == "raw":
            tiles.append((image, f"GelSight {side}"))
        else:
            tiles.append(
                (tactile_change(image, background), f"GelSight {side}, change x{DISPLAY_GAIN:g}")
            )
    return tiles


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
    return np.asarray(side_by_side(state_tiles(obs, "raw") + state_tiles(obs)[1:], height))
