"""What a real GelSight adds to Taxim's clean image: camera noise and the gel's own lighting.

Measured on the real sensor's calibration frames that ship with Taxim (``dataPack.npz``: the
pre-contact frame ``f0`` and 48 (GelSight) or 24 (GelSight Mini) frames of a ball pressed at
a known place), away from every press, at this project's 120 x 160 resolution (area
averaging of the 480 x 640 frames), by ``measure_noise``:

- **pixel noise**: the high-pass part (minus a 9 x 9 px local mean) of the difference of two
  frames, divided by sqrt(2), per channel: independent in every frame;
- **frame offset**: the standard deviation across frames of the mean change of the untouched
  gel, per channel: one number per channel per frame (exposure and LED drift);
- **lighting variation**: the smooth remainder of that difference (RMS, per channel, divided
  by sqrt(2)) and its correlation length (a Gaussian-filtered field whose correlation at 16 px
  matches). Within one recording this is the lighting of one gel changing between frames; a
  replaced gel (the paper replaced its gels several times) is modelled as a fixed field with
  these statistics, so ``gel`` > 0 differs from the calibrated gel 0 at least this much. How
  much real gels differ from each other is not measured: this is a lower bound.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

NATIVE_HW = (480, 640)  # the calibration frames
MEASURED_AT_W_PX = 160  # the resolution the figures are quoted at (120 x 160)
HIGH_PASS_PX = 9  # local-mean window separating pixel noise from smooth lighting changes
CORRELATION_LAG_PX = 16
GEL_SEED = 20180515  # the gels' lighting fields are a function of (seed, side, gel) only


@dataclass(frozen=True)
class NoiseFigures:
    """A GelSight's measured noise (digital numbers, 0-255, per R, G, B) at 120 x 160 px."""

    pixel_dn: tuple[float, float, float]
    frame_offset_dn: tuple[float, float, float]
    lighting_rms_dn: tuple[float, float, float]
    lighting_sigma_px: float  # Gaussian sigma of the lighting field at 160 px wide


# measure_noise(calibration), rounded; tests/sim/test_gelsight_noise.py re-measures them.
MEASURED = {
    "gelsight": NoiseFigures((1.15, 0.58, 0.81), (1.08, 0.31, 1.91), (2.39, 1.82, 2.33), 11.75),
    "gelsight_mini": NoiseFigures((0.88, 0.45, 0.71), (0.07, 0.03, 0.07), (0.36, 0.32, 0.43), 6.48),
}


def _calibration_frames(calibration: str) -> dict[str, np.ndarray]:
    import taxim

    folder = {"gelsight": taxim.CALIB_GELSIGHT, "gelsight_mini": taxim.CALIB_GELSIGHT_MINI}
    with np.load(Path(folder[calibration]) / "dataPack.npz", allow_pickle=False) as d:
        return {k: d[k] for k in ("f0", "imgs", "touch_center", "touch_radius")}


def _down(a: np.ndarray, factor: int) -> np.ndarray:
    h, w = a.shape[:2]
    return a.reshape(h // factor, factor, w // factor, factor, -1).mean(axis=(1, 3))


def measure_noise(calibration: str) -> NoiseFigures:
    """The figures above, measured from ``calibration``'s real frames (see the docstring)."""
    d = _calibration_frames(calibration)
    frames = d["imgs"].astype(np.float64)
    f0 = d["f0"].astype(np.float64)
    h, w = NATIVE_HW
    factor = w // MEASURED_AT_W_PX
    yy, xx = np.mgrid[:h, :w]
    pixel, offset, smooth, corr = [], [], [], []
    for i in range(len(frames)):
        c, r = d["touch_center"][i], float(d["touch_radius"][i])
        far = np.hypot(xx - c[0], yy - c[1]) > 1.5 * r + 20  # well away from the press
        far[:20], far[-20:], far[:, :20], far[:, -20:] = False, False, False, False
        keep = _down(far[..., None].astype(float), factor)[..., 0] > 0.999
        diff = _down(frames[i] - f0, factor)
        offset.append(diff[keep].mean(axis=0))
        diff -= offset[-1]
        low = ndimage.uniform_filter(diff, (HIGH_PASS_PX, HIGH_PASS_PX, 1))
        pixel.append((diff - low)[keep].std(axis=0))
        smooth.append(np.sqrt(np.maximum(diff[keep].var(axis=0) - pixel[-1] ** 2, 0.0)))
        lag = CORRELATION_LAG_PX
        both = keep[:, :-lag] & keep[:, lag:]
        a, b = low[:, :-lag][both], low[:, lag:][both]
        corr.append(np.mean([np.corrcoef(a[:, k], b[:, k])[0, 1] for k in range(3)]))
    # f0 is a single frame (two frames differ by as much as a frame and f0): / sqrt(2).
    root2 = math.sqrt(2.0)
    rho = float(np.clip(np.median(corr), 1e-3, 0.999))
    sigma = CORRELATION_LAG_PX / math.sqrt(-4.0 * math.log(rho))  # corr(d) = exp(-d^2/4s^2)
    return NoiseFigures(
        tuple(float(v) for v in np.median(pixel, axis=0) / root2),
        tuple(float(v) for v in np.std(offset, axis=0)),
        tuple(float(v) for v in np.median(smooth, axis=0) / root2),
        float(sigma),
    )


@functools.lru_cache(maxsize=32)
def gel_lighting_dn(calibration: str, height_px: int, width_px: int, side: int, gel: int):
    """The fixed lighting field (H, W, 3; DN) of gel ``gel`` on sensor ``side`` (0 | 1):
    zero for gel 0 (the calibrated gel), else smooth with the measured RMS and length."""
    out = np.zeros((height_px, width_px, 3), dtype=np.float32)
    if gel == 0:
        return out
    fig = MEASURED[calibration]
    rng = np.random.default_rng([GEL_SEED, side, gel])
    sigma = fig.lighting_sigma_px * width_px / MEASURED_AT_W_PX
    for k in range(3):
        field = ndimage.gaussian_filter(
            rng.standard_normal((height_px, width_px)), sigma, mode="wrap"
        )
        out[..., k] = (field - field.mean()) / field.std() * fig.lighting_rms_dn[k]
    out.setflags(write=False)
    return out


def sensor_frame(
    clean_dn: np.ndarray,
    calibration: str,
    lighting_dn: np.ndarray,
    rng: np.random.Generator | None,
) -> np.ndarray:
    """The camera's uint8 frame of a clean image (float DN, H x W x 3): the gel's lighting,
    this frame's offset and pixel noise (none without ``rng``) added, rounded and clipped as
    an 8-bit sensor does."""
    if rng is None:
        return np.clip(clean_dn + lighting_dn + 0.5, 0, 255).astype(np.uint8)
    fig = MEASURED[calibration]
    # The GelSight's noise is spatially correlated (JPEG, demosaicing): measured at 80, 160
    # and 320 px wide it stays within 10%, so it is not rescaled with the resolution.
    noise = rng.standard_normal(clean_dn.shape) * np.asarray(fig.pixel_dn)
    offset = rng.standard_normal(3) * np.asarray(fig.frame_offset_dn)
    frame = clean_dn + lighting_dn + noise + offset
    return np.clip(frame + 0.5, 0, 255).astype(np.uint8)
