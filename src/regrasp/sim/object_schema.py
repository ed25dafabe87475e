"""An object file's schema: YAML validated field by field into ``ObjectSpec``s, each error
naming the file, the object and the field (``sim.objects`` holds the specs and the loader)."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np

from regrasp.errors import RegraspError
from regrasp.fields import object_name_problem
from regrasp.sim.objects import (
    MATERIALS,
    MAX_MASS_KG,
    MAX_SIZE_M,
    MIN_MASS_KG,
    PRIMITIVE_SHAPES,
    SHAPES,
    SIZE_LENGTH,
    ObjectSet,
    ObjectSpec,
    ObjectSpecError,
    PartSpec,
    mesh_vertices,
)
from regrasp.sim.yaml_text import load_unique_keys

_OBJECT_KEYS = {
    "name",
    "shape",
    "size",
    "mesh",
    "scale",
    "parts",
    "mass",
    "com",
    "friction",
    "softness",
    "rgba",
    "material",
}
_PART_KEYS = {"shape", "size", "pos", "quat"}


class _Field:
    """Validation context: builds messages that name the file, the object and the field."""

    def __init__(self, source: str, obj: str):
        self.source, self.obj = source, obj

    def fail(self, field: str, problem: str) -> ObjectSpecError:
        return ObjectSpecError(f"{self.source}: object {self.obj}: field '{field}': {problem}")

    def number(
        self,
        field: str,
        value: Any,
        lo: float | None = None,
        lo_open: bool = True,
        hi: float | None = None,
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(field, f"must be a number, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise self.fail(field, f"must be finite, got {value!r}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            raise self.fail(field, f"must be {'>' if lo_open else '>='} {lo:g}, got {v:g}")
        if hi is not None and v > hi:
            raise self.fail(field, f"must be <= {hi:g}, got {v:g}")
        return v

    def vector(
        self,
        field: str,
        value: Any,
        length: int,
        positive: bool = False,
        lo: float | None = None,
        hi: float | None = None,
    ) -> tuple[float, ...]:
        if not isinstance(value, list | tuple) or len(value) != length:
            raise self.fail(field, f"must be a list of {length} numbers, got {value!r}")
        out = []
        for i, v in enumerate(value):
            if positive:
                out.append(self.number(f"{field}[{i}]", v, lo=0.0, hi=hi))
            else:
                out.append(self.number(f"{field}[{i}]", v, lo=lo, lo_open=False, hi=hi))
        return tuple(out)


def _parse_part(ctx: _Field, index: int, raw: Any) -> PartSpec:
    field = f"parts[{index}]"
    if not isinstance(raw, dict):
        raise ctx.fail(field, f"must be a mapping with shape, size, pos, got {raw!r}")
    unknown = set(raw) - _PART_KEYS
    if unknown:
        raise ctx.fail(field, f"unknown key(s) {sorted(unknown)}; allowed: {sorted(_PART_KEYS)}")
    shape = raw.get("shape")
    if shape not in PRIMITIVE_SHAPES:
        raise ctx.fail(f"{field}.shape", f"must be one of {PRIMITIVE_SHAPES}, got {shape!r}")
    for key in ("size", "pos"):
        if key not in raw:
            raise ctx.fail(f"{field}.{key}", "is required")
    size = ctx.vector(
        f"{field}.size", raw["size"], SIZE_LENGTH[shape], positive=True, hi=MAX_SIZE_M
    )
    pos = ctx.vector(f"{field}.pos", raw["pos"], 3, lo=-MAX_SIZE_M, hi=MAX_SIZE_M)
    quat = ctx.vector(f"{field}.quat", raw.get("quat", [1, 0, 0, 0]), 4)
    if np.linalg.norm(quat) < 1e-9:
        raise ctx.fail(f"{field}.quat", "must not be all zeros")
    return PartSpec(shape, size, pos, quat)  # type: ignore[arg-type]


def _parse_mesh(ctx: _Field, raw: dict, base_dir: Path | None) -> tuple[Path, tuple[float, ...]]:
    """A mesh object's file (checked readable) and scale."""
    if not isinstance(raw.get("mesh"), str):
        raise ctx.fail("mesh", "is required for shape mesh (a path relative to the YAML file)")
    mesh_path = Path(raw["mesh"])
    if not mesh_path.is_absolute() and base_dir is not None:
        mesh_path = base_dir / mesh_path
    if not mesh_path.is_file():
        raise ctx.fail("mesh", f"file not found: {mesh_path}")
    if mesh_path.suffix.lower() not in (".obj", ".stl"):
        raise ctx.fail("mesh", f"must be an .obj or .stl file, got {mesh_path.name}")
    try:
        vertices = mesh_vertices(mesh_path)
    except Exception as exc:  # trimesh raises many kinds
        raise ctx.fail("mesh", f"cannot be read ({exc})") from exc
    if not np.isfinite(vertices).all():
        raise ctx.fail("mesh", f"{mesh_path}: a vertex is not a finite number")
    if len(vertices) < 4 or np.ptp(vertices, axis=0).min() <= 0:
        raise ctx.fail(
            "mesh",
            f"{mesh_path}: {len(vertices)} vertices spanning no volume (a "
            "solid needs 4 or more, not in one plane)",
        )
    if "scale" not in raw:
        return mesh_path, (1.0, 1.0, 1.0)
    s = raw["scale"]
    if isinstance(s, list):
        return mesh_path, ctx.vector("scale", s, 3, positive=True)
    return mesh_path, (ctx.number("scale", s, lo=0.0),) * 3


def _parse_material(ctx: _Field, raw: dict) -> str:
    material = raw.get("material", "matte")
    if material not in MATERIALS:
        raise ctx.fail("material", f"must be one of {' | '.join(MATERIALS)}, got {material!r}")
    return material


def _parse_name(ctx: _Field, name: Any) -> str:
    problem = object_name_problem(name)
    if problem is not None:
        raise ctx.fail("name", problem)
    return name


def parse_object(raw: Any, index: int, source: str, base_dir: Path | None) -> ObjectSpec:
    """Validate one entry of ``objects:``; ``base_dir`` resolves relative mesh paths."""
    label = f"#{index}"
    if isinstance(raw, dict) and isinstance(raw.get("name"), str):
        label = f"{raw['name']!r} (#{index})"
    ctx = _Field(source, label)
    if not isinstance(raw, dict):
        raise ObjectSpecError(f"{source}: object #{index}: must be a mapping, got {raw!r}")
    unknown = set(raw) - _OBJECT_KEYS
    if unknown:
        raise ctx.fail(sorted(unknown)[0], f"unknown field; allowed: {sorted(_OBJECT_KEYS)}")
    for key in ("name", "shape", "mass", "friction"):
        if key not in raw:
            raise ctx.fail(key, "is required")
    name = _parse_name(ctx, raw["name"])
    shape = raw["shape"]
    if shape not in SHAPES:
        raise ctx.fail("shape", f"must be one of {' | '.join(SHAPES)}, got {shape!r}")
    mass = ctx.number("mass", raw["mass"], lo=MIN_MASS_KG, lo_open=False, hi=MAX_MASS_KG)
    friction = ctx.number("friction", raw["friction"], lo=0.0)
    softness = ctx.number("softness", raw.get("softness", 0.0), lo=0.0, lo_open=False, hi=1.0)
    com = ctx.vector("com", raw.get("com", [0, 0, 0]), 3, lo=-MAX_SIZE_M, hi=MAX_SIZE_M)
    material = _parse_material(ctx, raw)
    rgba = None
    if "rgba" in raw:
        rgba = ctx.vector("rgba", raw["rgba"], 4, lo=0.0, hi=1.0)
    size: tuple[float, ...] = ()
    mesh_path = None
    scale: tuple[float, ...] = (1.0, 1.0, 1.0)
    parts: tuple[PartSpec, ...] = ()
    if shape in PRIMITIVE_SHAPES:
        if "size" not in raw:
            raise ctx.fail("size", f"is required for shape {shape}")
        size = ctx.vector("size", raw["size"], SIZE_LENGTH[shape], positive=True, hi=MAX_SIZE_M)
    for key, needs in (("mesh", "mesh"), ("scale", "mesh"), ("parts", "compound")):
        if key in raw and shape != needs:
            raise ctx.fail(key, f"only allowed with shape: {needs}, this object is {shape}")
    if shape == "mesh":
        mesh_path, scale = _parse_mesh(ctx, raw, base_dir)
    if shape == "compound":
        raw_parts = raw.get("parts")
        if not isinstance(raw_parts, list) or not raw_parts:
            raise ctx.fail("parts", "is required for shape compound (a non-empty list)")
        parts = tuple(_parse_part(ctx, i, p) for i, p in enumerate(raw_parts))
    spec = ObjectSpec(
        name=name,
        shape=shape,
        size=size,
        mass_kg=mass,
        friction=friction,
        softness=softness,
        com_m=com,
        rgba=rgba,
        mesh_path=mesh_path,
        mesh_scale=scale,
        parts=parts,  # type: ignore[arg-type]
        material=material,
    )
    _check_extent(ctx, spec)
    return spec


def _check_extent(ctx: _Field, spec: ObjectSpec) -> None:
    """The whole object (a mesh after its scale, a compound's parts together) within the
    same bounds as a primitive's size: half-extents and the bounding box's centre."""
    lo, hi = spec.bounds_m()
    half, centre = (hi - lo) / 2, (hi + lo) / 2
    field = {"mesh": "scale", "compound": "parts"}.get(spec.shape, "size")
    if half.max() > MAX_SIZE_M:
        raise ctx.fail(field, f"the object's half-extent {half.max():g} m exceeds {MAX_SIZE_M:g} m")
    if np.abs(centre).max() > MAX_SIZE_M:
        raise ctx.fail(
            field,
            f"the object's centre lies {np.abs(centre).max():g} m off, beyond {MAX_SIZE_M:g} m",
        )


def parse_object_set(text: str, source: str, base_dir: Path | None = None) -> ObjectSet:
    """Validate the YAML text of an object set."""
    try:
        doc = load_unique_keys(text, source)
    except RegraspError as exc:
        raise ObjectSpecError(str(exc)) from exc
    if not isinstance(doc, dict) or not isinstance(doc.get("objects"), list):
        raise ObjectSpecError(f"{source}: must be a mapping with a list under 'objects:'")
    if not doc["objects"]:
        raise ObjectSpecError(f"{source}: 'objects:' is empty")
    extra = set(doc) - {"objects"}
    if extra:
        raise ObjectSpecError(f"{source}: unknown top-level key(s) {sorted(extra)}")
    objects = tuple(parse_object(raw, i, source, base_dir) for i, raw in enumerate(doc["objects"]))
    seen: set[str] = set()
    for obj in objects:
        if obj.name in seen:
            raise ObjectSpecError(f"{source}: object '{obj.name}': field 'name': duplicate name")
        seen.add(obj.name)
    digest = hashlib.sha256(text.encode()).hexdigest()
    return ObjectSet(source=source, objects=objects, content_sha256=digest)
