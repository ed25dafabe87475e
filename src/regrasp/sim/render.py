"""Offscreen rendering with one OpenGL context for the process and one MjrContext per model.

mujoco.Renderer binds a GL context to a single model and size; the world rebuilds its model
when the object changes and renders several cameras at several sizes, so it keeps one context
and switches models instead. Depth conversion follows mujoco.Renderer's (reversed Z).
"""

from __future__ import annotations

import importlib
import os

import mujoco
import numpy as np

from regrasp.errors import CommandError

_GL_CONTEXTS: dict[tuple[int, int], object] = {}


def _context_class():
    """The GL context class MUJOCO_GL names (regrasp sets egl), even if mujoco was imported
    before regrasp and picked its default."""
    backend = os.environ.get("MUJOCO_GL", "egl").lower()
    if backend in ("egl", "osmesa", "glfw"):
        return importlib.import_module(f"mujoco.{backend}").GLContext
    return mujoco.GLContext


def _preload_torchvision() -> None:
    """Import torchvision before the first OpenGL context: importing it after Mesa's software
    renderer is loaded crashes the process (segmentation fault; seen with torch 2.14.1,
    torchvision 0.29.1 and Mesa 22.3.6 llvmpipe). A world and a model share many processes."""
    try:
        import torchvision  # noqa: F401
    except ImportError:
        pass


def _gl_context(width: int, height: int):
    key = (width, height)
    if not _GL_CONTEXTS:
        _preload_torchvision()
    if key not in _GL_CONTEXTS:
        ctx = _context_class()(width, height)
        _GL_CONTEXTS[key] = ctx
    ctx = _GL_CONTEXTS[key]
    ctx.make_current()
    return ctx


def geom_groups(*groups: int) -> mujoco.MjvOption:
    """A scene option that shows exactly the given geom groups."""
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 0
    for g in groups:
        opt.geomgroup[g] = 1
    return opt


def visual_assets_key(model: mujoco.MjModel) -> str:
    """What a MuJoCo render context holds of a model, hashed: its meshes, textures, height
    fields, skins and flexes (primitives are tessellated from the quality settings alone,
    materials and poses come with each frame's scene). Two models with the same key can share
    one context."""
    import hashlib

    h = hashlib.sha256()
    counts = (model.nmesh, model.ntex, model.nhfield, model.nskin, model.nflex)
    h.update(repr(counts).encode())
    for name in (
        "mesh_vert",
        "mesh_face",
        "mesh_normal",
        "mesh_texcoord",
        "tex_data",
        "tex_height",
        "tex_width",
        "hfield_data",
        "hfield_size",
    ):
        h.update(np.ascontiguousarray(getattr(model, name)).tobytes())
    return h.hexdigest()


class OffscreenRenderer:
    """RGB and metric depth images of a model's named cameras."""

    def __init__(
        self,
        model: mujoco.MjModel,
        max_geom: int = 2000,
        tessellation: tuple[int, int] | None = None,
        assets_key: str | None = None,
    ):
        """``tessellation`` = (numslices, numstacks) for this context's primitive meshes;
        the GelSights need fine curved surfaces, a 128x128 camera does not. ``assets_key``:
        ``visual_assets_key(model)``, when the caller has it."""
        self.model = model
        self._width = int(model.vis.global_.offwidth)
        self._height = int(model.vis.global_.offheight)
        _gl_context(self._width, self._height)
        quality = model.vis.quality
        saved = (quality.numslices, quality.numstacks)
        if tessellation is not None:
            quality.numslices, quality.numstacks = tessellation
        try:
            self._ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        finally:
            quality.numslices, quality.numstacks = saved
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._ctx)
        self._ctx.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._max_geom = max_geom
        self._tessellation = tessellation
        self._assets = assets_key or visual_assets_key(model)
        self._scene = mujoco.MjvScene(model, maxgeom=max_geom)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._pert = mujoco.MjvPerturb()

    def rebind(
        self, model: mujoco.MjModel, tessellation: tuple[int, int] | None, assets_key: str
    ) -> bool:
        """Serve ``model`` (whose ``visual_assets_key`` is ``assets_key``) from this context
        when it holds the same visual assets at the same offscreen size and tessellation
        (building a finely tessellated context costs about 40 ms per object placement);
        False when a new renderer is needed."""
        same = (
            self._ctx is not None
            and tessellation == self._tessellation
            and int(model.vis.global_.offwidth) == self._width
            and int(model.vis.global_.offheight) == self._height
            and assets_key == self._assets
        )
        if same:
            self.model = model
            self._scene = mujoco.MjvScene(model, maxgeom=self._max_geom)
        return same

    def _draw(
        self, data: mujoco.MjData, camera: str, height: int, width: int, option: mujoco.MjvOption
    ) -> mujoco.MjrRect:
        if width > self._width or height > self._height:
            raise CommandError(
                f"{width}x{height} exceeds the offscreen buffer {self._width}x{self._height}"
            )
        cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise CommandError(f"no camera named {camera!r}")
        _gl_context(self._width, self._height)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._ctx)
        self._camera.fixedcamid = cam_id
        mujoco.mjv_updateScene(
            self.model,
            data,
            option,
            self._pert,
            self._camera,
            mujoco.mjtCatBit.mjCAT_ALL.value,
            self._scene,
        )
        rect = mujoco.MjrRect(0, 0, width, height)
        mujoco.mjr_render(rect, self._scene, self._ctx)
        return rect

    def rgb(self, data, camera: str, height: int, width: int, option) -> np.ndarray:
        """uint8 (H, W, 3), top row first."""
        rect = self._draw(data, camera, height, width, option)
        out = np.empty((height, width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(out, None, rect, self._ctx)
        return np.ascontiguousarray(np.flipud(out))

    def depth(self, data, camera: str, height: int, width: int, option) -> np.ndarray:
        """float32 (H, W) distance along the optical axis (m); background reads as far plane."""
        rect = self._draw(data, camera, height, width, option)
        buf = np.empty((height, width), dtype=np.float32)
        mujoco.mjr_readPixels(None, buf, rect, self._ctx)
        extent = self.model.stat.extent
        znear = np.float32(self.model.vis.map.znear * extent)
        zfar = np.float32(self.model.vis.map.zfar * extent)
        z = buf.astype(np.float64)
        if self._scene.camera[0].orthographic:
            z = zfar - z * (zfar - znear)
        else:
            c = -(zfar + znear) / (zfar - znear)
            d = -(np.float32(2) * zfar * znear) / (zfar - znear)
            c = np.float32(-0.5) * c - np.float32(0.5)
            d = np.float32(-0.5) * d
            z = d / (z + c)
        z = np.clip(z, znear, zfar)  # float round-off puts the far plane a hair beyond zfar
        return np.ascontiguousarray(np.flipud(z.astype(np.float32)))

    def close(self) -> None:
        if self._ctx is not None:
            _gl_context(self._width, self._height)
            self._ctx.free()
            self._ctx = None
