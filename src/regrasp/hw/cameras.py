"""Real sensors giving what the simulator's give: GelSight frames (a UVC camera behind the
gel, through OpenCV) and the front RGB-D camera, or recorded frames of either.

A GelSight frame is cropped to the gel's calibrated region and resized to the simulator's
GelSight size (``regrasp.images``); the frame taken just before a close is the pre-contact
frame (``capture_background``), as in the simulator. The depth camera turns its depth image
into table-frame points with its pinhole intrinsics and its calibrated pose, for the same
cylinder fit the simulated robot starts from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
from PIL import Image

from regrasp.errors import RegraspError
from regrasp.hw.adapters import load_adapter
from regrasp.images import crop_px, fit_image, rgb_uint8

FRAME_SUFFIXES = (".png", ".jpg", ".jpeg", ".npy")


class SensorError(RegraspError):
    """A camera that cannot be opened or read, or a recording that is not one."""


class FrameSource(Protocol):
    def read(self) -> np.ndarray:
        """The next frame: H x W x 3 uint8 RGB, or a depth image."""
        ...

    def close(self) -> None: ...


class OpenCVCamera:
    """A UVC camera (a GelSight's webcam, a colour camera) by device index or path.
    ``flush_frames`` stale frames are dropped before each read (webcams buffer some)."""

    def __init__(self, device: int | str, flush_frames: int = 2):
        try:
            import cv2
        except ImportError as exc:
            raise SensorError(
                "reading a camera needs OpenCV: pip install 'regrasp[hw]' (opencv-python-headless)"
            ) from exc
        self._cv2, self.device, self.flush_frames = cv2, device, flush_frames
        self._cap = cv2.VideoCapture(device)
        if not self._cap.isOpened():
            raise SensorError(f"camera {device!r}: cannot be opened")

    def read(self) -> np.ndarray:
        for _ in range(self.flush_frames):
            self._cap.grab()
        ok, frame = self._cap.read()
        if not ok:
            raise SensorError(f"camera {self.device!r}: no frame")
        return rgb_uint8(frame, f"camera {self.device!r}", bgr=True)

    def close(self) -> None:
        self._cap.release()


class RecordedFrames:
    """Frames recorded into a folder (PNG/JPEG colour images or .npy arrays), in name order,
    from the first again after the last."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise SensorError(f"{self.folder}: no such folder of recorded frames")
        self.files = sorted(p for p in self.folder.iterdir() if p.suffix.lower() in FRAME_SUFFIXES)
        if not self.files:
            raise SensorError(f"{self.folder}: no frames ({', '.join(FRAME_SUFFIXES)})")
        self._next = 0

    def read(self) -> np.ndarray:
        path = self.files[self._next % len(self.files)]
        self._next += 1
        try:
            if path.suffix.lower() == ".npy":
                return np.load(path, allow_pickle=False)
            with Image.open(path) as img:
                return np.array(img.convert("RGB"))
        except (OSError, ValueError) as exc:
            raise SensorError(f"{path}: not a readable frame ({exc})") from exc

    def close(self) -> None:
        pass


class OpenNIDepth:
    """Depth frames (uint16 millimetres) of an OpenNI2 device (Kinect, Asus Xtion, some
    RealSense models) through OpenCV's OpenNI2 backend."""

    def __init__(self, device: int = 0):
        try:
            import cv2
        except ImportError as exc:
            raise SensorError("reading a depth camera needs OpenCV built with OpenNI2") from exc
        self._cv2 = cv2
        self._cap = cv2.VideoCapture(cv2.CAP_OPENNI2 + int(device))
        if not self._cap.isOpened():
            raise SensorError(f"OpenNI2 depth camera {device}: cannot be opened")

    def read(self) -> np.ndarray:
        if not self._cap.grab():
            raise SensorError("OpenNI2 depth camera: no frame")
        ok, depth = self._cap.retrieve(None, self._cv2.CAP_OPENNI_DEPTH_MAP)
        if not ok:
            raise SensorError("OpenNI2 depth camera: no depth map")
        return depth

    def close(self) -> None:
        self._cap.release()


def open_source(settings, dry_run: bool = False) -> FrameSource:
    """The frames ``settings`` (``hw.config.SourceSettings``) name: a recording, a registered
    adapter (``hw.adapters``; never built in a dry run), an OpenNI2 depth device or an
    OpenCV camera."""
    if settings.recorded is not None:
        return RecordedFrames(settings.recorded)
    if settings.adapter is not None:
        if dry_run:
            raise SensorError(
                f"adapter {settings.adapter!r} is not built in a dry run; give the sensor a "
                "`recorded` folder of frames for the dry run"
            )
        return load_adapter(settings.adapter, settings.options, "adapter")
    if settings.device is None:
        raise SensorError(
            "a sensor needs a device (index or path), a recorded folder or an adapter"
        )
    return OpenNIDepth(int(settings.device)) if settings.openni else OpenCVCamera(settings.device)


@dataclass
class GelSightReader:
    """One GelSight: frames cropped (pixels at each edge: top, bottom, left, right) and sized
    as the simulator's (height, width)."""

    source: FrameSource
    size_px: tuple[int, int]
    crop: tuple[int, int, int, int] = (0, 0, 0, 0)
    background: np.ndarray | None = field(default=None, init=False)

    def read(self) -> np.ndarray:
        frame = rgb_uint8(self.source.read(), "GelSight frame")
        return fit_image(crop_px(frame, *self.crop), *self.size_px)

    def capture_background(self) -> np.ndarray:
        """The pre-contact frame: taken now, with the fingers open, just before a close."""
        self.background = self.read()
        return self.background.copy()

    def pre_contact(self) -> np.ndarray:
        if self.background is None:
            self.capture_background()
        return self.background.copy()


@dataclass
class DepthCamera:
    """The front RGB-D camera. Intrinsics (fx, fy, cx, cy) in pixels of the depth image;
    ``camera_to_table`` the 4 x 4 pose of its optical frame (x right, y down, z forward) in
    the table frame; depth frames in ``depth_scale_m`` metres per unit (0.001: millimetres;
    0 marks no reading)."""

    color: FrameSource
    depth: FrameSource
    intrinsics: tuple[float, float, float, float]
    camera_to_table: np.ndarray
    rgb_size_px: tuple[int, int]
    depth_scale_m: float = 0.001

    def __post_init__(self) -> None:
        self.camera_to_table = np.asarray(self.camera_to_table, dtype=float)
        if self.camera_to_table.shape != (4, 4):
            raise SensorError(f"camera_to_table must be 4 x 4, got {self.camera_to_table.shape}")

    def rgb(self) -> np.ndarray:
        return fit_image(rgb_uint8(self.color.read(), "camera frame"), *self.rgb_size_px)

    def depth_m(self) -> np.ndarray:
        d = np.asarray(self.depth.read())
        if d.ndim != 2:
            raise SensorError(f"a depth frame must be H x W, got shape {d.shape}")
        return d.astype(np.float64) * self.depth_scale_m

    def position(self) -> np.ndarray:
        return self.camera_to_table[:3, 3].copy()

    def points(self, max_range_m: float = 2.0) -> np.ndarray:
        """(N, 3) table-frame points of the valid depth pixels within ``max_range_m``."""
        z = self.depth_m()
        v, u = np.indices(z.shape, dtype=np.float64)
        fx, fy, cx, cy = self.intrinsics
        cam = np.stack([(u - cx) / fx * z, (v - cy) / fy * z, z], axis=-1).reshape(-1, 3)
        valid = (cam[:, 2] > 0) & (cam[:, 2] < max_range_m)
        r, t = self.camera_to_table[:3, :3], self.camera_to_table[:3, 3]
        return cam[valid] @ r.T + t
