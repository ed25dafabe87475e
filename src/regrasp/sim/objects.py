"""Object library: YAML object sets, validated into frozen specs the world turns into MJCF.

Schema (one file, a list under ``objects:``; sizes in metres with MuJoCo's geom ``size``
semantics, mass in kg). Every field is validated and an error names the file, the object and
the field. Unknown fields are rejected so that a typo never silently becomes a default.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from regrasp.errors import ConfigError, RegraspError, UnknownNameError
from regrasp.fields import OBJECT_NAME_MAX_CHARS
from regrasp.sim.yaml_text import load_unique_keys, read_utf8

PRIMITIVE_SHAPES = ("box", "cylinder", "sphere", "capsule", "ellipsoid")
SHAPES = PRIMITIVE_SHAPES + ("mesh", "compound")
# Surface classes for the depth camera (regrasp.sim.depth_sensor says what each returns).
MATERIALS = ("matte", "dark", "glossy", "transparent")
SIZE_LENGTH = {"box": 3, "cylinder": 2, "sphere": 1, "capsule": 2, "ellipsoid": 3}
BUILTIN_SETS = ("train", "easy", "hard")
_NAME_RE = re.compile(r"^[A-Za-z0-9_-]+$")
# Sanity bounds that catch unit slips (grams written as kilograms, millimetres as metres):
# the simulated table and the WSG-50 (110 mm stroke) hold nothing near them.
MAX_MASS_KG, MAX_SIZE_M = 10.0, 0.5


_OBJECT_KEYS = {"name", "shape", "size", "mesh", "scale", "parts", "mass", "com", "friction",
                "softness", "rgba", "material"}  # fmt: skip
_PART_KEYS = {"shape", "size", "pos", "quat"}


def name_seed(name: str) -> int:
    """A stable 63-bit integer for an object's name: its random streams (placements in an
    evaluation) are the same whichever set or subset it is evaluated in."""
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "big") >> 1


class ObjectSpecError(RegraspError):
    """An object-set file that does not follow the schema; the message names file, object, field."""


@dataclass(frozen=True)
class PartSpec:
    """One primitive of a compound object, placed in the object's frame (m, quaternion w x y z)."""

    shape: str
    size: tuple[float, ...]
    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ObjectSpec:
    """A graspable object. The body frame is the geometric centre (bounding-box centre)."""

    name: str
    shape: str
    size: tuple[float, ...]
    mass_kg: float
    friction: float
    softness: float = 0.0
    com_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] | None = None
    mesh_path: Path | None = None
    mesh_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    parts: tuple[PartSpec, ...] = ()
    material: str = "matte"  # what the depth camera sees: regrasp.sim.depth_sensor.MATERIALS

    @property
    def color(self) -> tuple[float, float, float, float]:
        """The colour: given, or derived from the name alone (never from a physical property)."""
        if self.rgba is not None:
            return self.rgba
        digest = hashlib.sha256(self.name.encode()).digest()
        r, g, b = (0.15 + 0.8 * digest[i] / 255 for i in range(3))
        return (r, g, b, 1.0)

    def half_extents_m(self) -> np.ndarray:
        """Half-extents of the axis-aligned bounding box in the object frame (m)."""
        lo, hi = self.bounds_m()
        return (hi - lo) / 2

    def bounds_m(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) corners of the bounding box in the object frame (m)."""
        if self.shape == "mesh":
            vertices = mesh_vertices(self.mesh_path) * np.asarray(self.mesh_scale)
            return vertices.min(axis=0), vertices.max(axis=0)
        if self.shape == "compound":
            corners = [_part_bounds(p) for p in self.parts]
            return np.min([c[0] for c in corners], axis=0), np.max([c[1] for c in corners], axis=0)
        return _part_bounds(PartSpec(self.shape, self.size, (0.0, 0.0, 0.0)))

    @property
    def height_m(self) -> float:
        lo, hi = self.bounds_m()
        return float(hi[2] - lo[2])


@dataclass(frozen=True)
class ObjectSet:
    """A validated, ordered set of objects with the hash of the file it came from."""

    source: str
    objects: tuple[ObjectSpec, ...]
    content_sha256: str

    def names(self) -> list[str]:
        return [o.name for o in self.objects]

    def get(self, name: str) -> ObjectSpec:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise UnknownNameError(
            f"no object named {name!r} in {self.source}; known: {', '.join(self.names())}"
        )

    def __len__(self) -> int:
        return len(self.objects)

    def subset(self, names: list[str] | tuple[str, ...]) -> ObjectSet:
        """The named objects, in the given order (unknown names raise KeyError)."""
        if not names:
            raise ConfigError("objects", f"of a subset of {self.source}: need at least one name")
        picked = tuple(self.get(n) for n in names)
        digest = hashlib.sha256(f"{self.content_sha256}:{','.join(names)}".encode()).hexdigest()
        return ObjectSet(f"{self.source}[{','.join(names)}]", picked, digest)


def _part_bounds(part: PartSpec) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds (m) of a rotated primitive, from its local box corners."""
    s = part.size
    if part.shape == "box" or part.shape == "ellipsoid":
        half = np.array(s[:3])
    elif part.shape == "sphere":
        half = np.array([s[0]] * 3)
    elif part.shape == "cylinder":
        half = np.array([s[0], s[0], s[1]])
    elif part.shape == "capsule":
        half = np.array([s[0], s[0], s[1] + s[0]])
    else:  # pragma: no cover - validated before
        raise ValueError(part.shape)
    rot = quat_to_mat(part.quat)
    extent = np.abs(rot) @ half
    pos = np.asarray(part.pos)
    return pos - extent, pos + extent


def quat_to_mat(q: tuple[float, ...]) -> np.ndarray:
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


_MESH_CACHE: dict[Path, np.ndarray] = {}


def mesh_vertices(path: Path | None) -> np.ndarray:
    import trimesh

    assert path is not None
    if path not in _MESH_CACHE:
        mesh = trimesh.load(path, force="mesh", process=False)
        _MESH_CACHE[path] = np.asarray(mesh.vertices, dtype=float)
    return _MESH_CACHE[path]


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
    size = ctx.vector(f"{field}.size", raw["size"], SIZE_LENGTH[shape], positive=True)
    pos = ctx.vector(f"{field}.pos", raw["pos"], 3)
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
    if len(vertices) < 4 or np.ptp(vertices, axis=0).min() <= 0:
        raise ctx.fail("mesh", f"{mesh_path}: {len(vertices)} vertices spanning no volume (a "
                               "solid needs 4 or more, not in one plane)")  # fmt: skip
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
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ctx.fail("name", f"must use only letters, digits, _ and -, got {name!r}")
    if len(name) > OBJECT_NAME_MAX_CHARS:
        raise ctx.fail("name", f"must be at most {OBJECT_NAME_MAX_CHARS} characters, got "
                               f"{len(name)}")  # fmt: skip
    return name


def parse_object(raw: Any, index: int, source: str, base_dir: Path | None) -> ObjectSpec:
    """Validate one entry of ``objects:``; ``base_dir`` resolves relative mesh paths."""
    label = f"#{index}"
    if isinstance(raw, dict) and isinstance(raw.get("name"), str):
        label = f"'{raw['name']}' (#{index})"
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
    mass = ctx.number("mass", raw["mass"], lo=0.0, hi=MAX_MASS_KG)
    friction = ctx.number("friction", raw["friction"], lo=0.0)
    softness = ctx.number("softness", raw.get("softness", 0.0), lo=0.0, lo_open=False, hi=1.0)
    com = ctx.vector("com", raw.get("com", [0, 0, 0]), 3)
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
    return ObjectSpec(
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


def builtin_set_path(name: str) -> Path:
    return Path(str(resources.files("regrasp.sim") / "assets" / "objects" / f"{name}.yaml"))


def load_object_set(set_or_file: str | Path) -> ObjectSet:
    """Load a built-in set by name (train, easy, hard) or an object YAML file by path."""
    key = str(set_or_file)
    if key in BUILTIN_SETS:
        path = builtin_set_path(key)
    else:
        path = Path(key)
        if not path.is_file():
            raise ObjectSpecError(
                f"unknown object set {key!r}: not a built-in set ({', '.join(BUILTIN_SETS)}) "
                "and no such file"
            )
    try:
        text = read_utf8(path)
    except RegraspError as exc:
        raise ObjectSpecError(str(exc)) from exc
    return parse_object_set(text, source=str(path), base_dir=path.parent)
