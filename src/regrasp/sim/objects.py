"""Object library: YAML object sets, validated into frozen specs the world turns into MJCF.

Schema (one file, a list under ``objects:``; sizes in metres with MuJoCo's geom ``size``
semantics, mass in kg). Every field is validated and an error names the file, the object and
the field. Unknown fields are rejected so that a typo never silently becomes a default.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from regrasp.errors import ConfigError, RegraspError, UnknownNameError
from regrasp.sim.yaml_text import read_utf8

PRIMITIVE_SHAPES = ("box", "cylinder", "sphere", "capsule", "ellipsoid")
SHAPES = PRIMITIVE_SHAPES + ("mesh", "compound")
# Surface classes for the depth camera (regrasp.sim.depth_sensor says what each returns).
MATERIALS = ("matte", "dark", "glossy", "transparent")
SIZE_LENGTH = {"box": 3, "cylinder": 2, "sphere": 1, "capsule": 2, "ellipsoid": 3}
BUILTIN_SETS = ("train", "easy", "hard")
COLOUR_LO, COLOUR_SPAN = 0.15, 0.8  # each channel of a drawn colour in [0.15, 0.95]

# Sanity bounds that catch unit slips (grams written as kilograms, millimetres as metres):
# the simulated table and the WSG-50 (110 mm stroke) hold nothing near them. MAX_SIZE_M bounds
# every half-extent (a primitive's size, a part's, a mesh's after scale, the whole object's)
# and every offset (a part's position, the centre of mass, a mesh's bounding-box centre).
# MIN_MASS_KG: a gram, a sanity bound below every object this project uses (the lightest:
# the rule-book table-tennis ball, 2.7 g; the lightest training object, 4.4 g). It refuses
# absurd values (1e-300 kg); how the simulation behaves between 1 g and 2.7 g was not
# measured.
MAX_MASS_KG, MAX_SIZE_M, MIN_MASS_KG = 10.0, 0.5, 0.001


def drawn_colour(rgb, full_scale: float = 1.0) -> tuple[float, float, float, float]:
    """An opaque colour from three numbers in [0, full_scale]: the one rule for every drawn
    colour (an object's from its name, or one drawn per trial)."""
    r, g, b = (COLOUR_LO + COLOUR_SPAN * v / full_scale for v in rgb)
    return (r, g, b, 1.0)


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
        return drawn_colour(digest[:3], full_scale=255)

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
            corners = [part_bounds(p) for p in self.parts]
            return np.min([c[0] for c in corners], axis=0), np.max([c[1] for c in corners], axis=0)
        return part_bounds(PartSpec(self.shape, self.size, (0.0, 0.0, 0.0)))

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


def part_bounds(part: PartSpec) -> tuple[np.ndarray, np.ndarray]:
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
    from regrasp.sim.object_schema import parse_object_set  # which imports the specs above

    try:
        text = read_utf8(path)
    except RegraspError as exc:
        raise ObjectSpecError(str(exc)) from exc
    return parse_object_set(text, source=str(path), base_dir=path.parent)
