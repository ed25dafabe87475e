"""Camera frames to the sizes the dataset stores: one home for cropping and resizing images
from outside the simulator (the Feeling-of-Success import, the real GelSight and camera
readers), so that a real frame reaches the network as a simulated one does."""

from __future__ import annotations

import numpy as np
from PIL import Image

from regrasp.errors import RegraspError


def rgb_uint8(image, what: str, bgr: bool = False) -> np.ndarray:
    """``image`` as an H x W x 3 uint8 array (an alpha channel dropped; ``bgr``: the channel
    order OpenCV uses, reversed). RegraspError names ``what`` when it is no colour image."""
    a = np.asarray(image)
    if a.dtype != np.uint8:
        raise RegraspError(f"{what}: expected a uint8 colour image, got dtype {a.dtype}")
    if a.ndim != 3 or a.shape[2] not in (3, 4) or min(a.shape[:2]) < 1:
        raise RegraspError(f"{what}: expected an H x W x 3 colour image, got shape {a.shape}")
    a = a[:, :, :3]
    return np.ascontiguousarray(a[:, :, ::-1] if bgr else a)


def crop_px(
    image: np.ndarray, top: int = 0, bottom: int = 0, left: int = 0, right: int = 0
) -> np.ndarray:
    """``image`` without that many pixels at each edge (a sensor's calibrated crop)."""
    h, w = image.shape[:2]
    if min(top, bottom, left, right) < 0 or top + bottom >= h or left + right >= w:
        raise RegraspError(
            f"crop (top {top}, bottom {bottom}, left {left}, right {right} px) "
            f"does not fit a {h}x{w} image"
        )
    return image[top : h - bottom, left : w - right]


def fit_image(image: np.ndarray, height_px: int, width_px: int) -> np.ndarray:
    """``image`` (H x W x 3 uint8) cropped about its centre to the aspect ratio of
    ``height_px`` x ``width_px`` (nothing is stretched), then resized to it with Pillow's
    antialiased bilinear filter."""
    h, w = image.shape[:2]
    if h * width_px > w * height_px:  # too tall: crop rows
        keep = max(1, round(w * height_px / width_px))
        top = (h - keep) // 2
        image = image[top : top + keep]
    elif h * width_px < w * height_px:  # too wide: crop columns
        keep = max(1, round(h * width_px / height_px))
        left = (w - keep) // 2
        image = image[:, left : left + keep]
    if image.shape[:2] == (height_px, width_px):
        return np.ascontiguousarray(image)
    resized = Image.fromarray(np.ascontiguousarray(image)).resize(
        (width_px, height_px), Image.Resampling.BILINEAR
    )
    return np.array(resized, dtype=np.uint8)  # writable, as torch wants it
