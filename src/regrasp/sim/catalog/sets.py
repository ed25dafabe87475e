"""The built-in object sets (train, easy, hard) and their meshes, written deterministically
(``python -m regrasp.sim.catalog``, or ``make objects``).

Train objects are real household objects at their published sizes and masses
(``regrasp.sim.catalog.household``); colours are drawn independently of every physical property
(colour is not a label).
Easy and hard use the paper's test masses; "hard" objects are compliant, small, irregular,
slippery or have an off-centre mass.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import trimesh
import yaml

from regrasp.sim.catalog.household import FRICTION, household_objects
from regrasp.sim.compliance import softness_of
from regrasp.sim.objects import name_seed

ASSETS = Path(__file__).resolve().parents[1] / "assets" / "objects"  # the built-in sets
TOOL = "python -m regrasp.sim.catalog"  # what a generated file names as its writer
EASY_MASSES_G = [215, 160, 40, 125, 125, 65, 135, 30, 380, 140, 10]
HARD_MASSES_G = [230, 120, 195, 50, 70, 85, 38, 165, 65, 340, 110]
LYING = [0.7071068, 0.0, 0.7071068, 0.0]  # z axis turned onto x
# Young's moduli of the soft test objects (GelSight-lab/TactileEstimateModulus,
# data/dataset_objects_and_compliance.csv: foam_banana, sponge dry, stuffed_animal, the rubber
# fake_bear (a solid rubber toy: a hollow duck is softer), squishy_animal).
MODULUS_PA = {
    "foam": 3.0e5,
    "dry_sponge": 4.5e5,
    "stuffed_animal": 1.0e4,
    "rubber_toy": 6.37e5,
    "squishy_toy": 1.3e4,
}


def r3(values) -> list[float]:
    return [round(float(v), 4) for v in values]


def frustum_mesh(r_bottom: float, r_top: float, half_h: float, sections: int) -> trimesh.Trimesh:
    mesh = trimesh.creation.cylinder(radius=1.0, height=2 * half_h, sections=sections)
    v = mesh.vertices.copy()
    top = v[:, 2] > 0
    v[top, :2] *= r_top
    v[~top, :2] *= r_bottom
    return trimesh.Trimesh(v, mesh.faces, process=True)


def rock_mesh(rng: np.random.Generator, half: np.ndarray) -> trimesh.Trimesh:
    pts = rng.normal(size=(60, 3))
    pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    pts *= rng.uniform(0.7, 1.0, size=(60, 1))
    return trimesh.convex.convex_hull(pts * half)


def write_mesh(mesh: trimesh.Trimesh, name: str, out: Path) -> str:
    # Centre on the bounding box: the object frame is the bounding-box centre.
    lo, hi = mesh.bounds
    mesh = mesh.copy()
    mesh.apply_translation(-(lo + hi) / 2)
    rel = f"meshes/{name}.obj"
    mesh.export(out / rel, file_type="obj")
    return rel


def colour(rng: np.random.Generator) -> list[float]:
    return r3([*rng.uniform(0.1, 0.95, size=3), 1.0])


# What the test objects are made of, for the depth camera (regrasp.sim.depth_sensor): glazed
# ceramic, metal, glass and smooth plastic are glossy; paper, card, foam, cloth, wood and stone
# matte. None is `transparent`: a wholly clear object is invisible to the front camera from
# its 30 degree elevation (no Fresnel return reaches it), while the paper's Kinect did find
# the water bottle (its label and cap) and the spice jar (its contents). Training objects are
# household objects: regrasp.sim.catalog.household.
MATERIAL = {
    "green_tea_cup": "glossy",
    "soda_can": "glossy",
    "tennis_tin": "glossy",
    "spice_jar": "glossy",
    "water_bottle": "glossy",
    "lotion_bottle": "glossy",
    "slippery_bottle": "glossy",
    "rubber_duck": "glossy",
    "mug": "glossy",
    "marker": "glossy",
    "glue_stick": "glossy",
    "top_heavy_can": "glossy",
}


# The test objects' friction, from the same measured table as the training objects' (by
# surface: regrasp.sim.catalog.household). Two keep their own: the slippery bottle (0.15, the
# object's defining property) and the rock (0.3); neither has a measurement.
SURFACE = {
    "green_tea_cup": "glass",
    "soda_can": "metal",
    "foam_block": "foam",
    "snack_box": "paper",
    "tennis_tin": "metal",
    "toy_ball": "plastic",
    "spice_jar": "glass",
    "sponge": "foam",
    "water_bottle": "plastic",
    "lotion_bottle": "plastic",
    "paper_cup": "paper",
    "hammer": "wood",
    "plush_toy": "felt",
    "small_die": "plastic",
    "rubber_duck": "foam",
    "mug": "glass",
    "marker": "plastic",
    "glue_stick": "plastic",
    "top_heavy_can": "metal",
    "stress_ball": "foam",
}


def _finish(objs: list[dict], rng: np.random.Generator) -> list[dict]:
    """Colour, depth material and measured friction of the test objects."""
    for o in objs:
        o["rgba"] = colour(rng)
        if o["name"] in MATERIAL:
            o["material"] = MATERIAL[o["name"]]
        if o["name"] in SURFACE:
            o["friction"] = FRICTION[SURFACE[o["name"]]]
    return objs


# The test objects, in the order of their masses (the paper's); ``None``: filled in when written
EASY: list[dict] = [
    {
        "name": "green_tea_cup",
        "shape": "cylinder",
        "size": [0.035, 0.05],
        "mass": None,
        "friction": 0.8,
    },
    {
        "name": "soda_can",
        "shape": "cylinder",
        "size": [0.033, 0.061],
        "mass": None,
        "friction": 0.6,
    },
    {
        "name": "foam_block",
        "shape": "box",
        "size": [0.03, 0.025, 0.04],
        "mass": None,
        "friction": 1.0,
        "softness": softness_of(MODULUS_PA["foam"]),
    },
    {
        "name": "snack_box",
        "shape": "box",
        "size": [0.02, 0.035, 0.07],
        "mass": None,
        "friction": 0.7,
    },
    {
        "name": "tennis_tin",
        "shape": "cylinder",
        "size": [0.037, 0.08],
        "mass": None,
        "friction": 0.7,
    },
    {"name": "toy_ball", "shape": "sphere", "size": [0.035], "mass": None, "friction": 0.9},
    {
        "name": "spice_jar",
        "shape": "cylinder",
        "size": [0.025, 0.05],
        "mass": None,
        "friction": 0.6,
    },
    {
        "name": "sponge",
        "shape": "box",
        "size": [0.045, 0.03, 0.02],
        "mass": None,
        "friction": 1.1,
        "softness": softness_of(MODULUS_PA["dry_sponge"]),
    },
    {
        "name": "water_bottle",
        "shape": "compound",
        "mass": None,
        "friction": 0.6,
        "parts": [
            {"shape": "cylinder", "size": [0.032, 0.07], "pos": [0, 0, -0.02]},
            {"shape": "cylinder", "size": [0.014, 0.02], "pos": [0, 0, 0.07]},
        ],
    },
    {
        "name": "lotion_bottle",
        "shape": "mesh",
        "mass": None,
        "friction": 0.6,
        "mesh": None,
    },
    {
        "name": "paper_cup",
        "shape": "mesh",
        "mass": None,
        "friction": 0.7,
        "mesh": None,
    },
]
HARD: list[dict] = [
    {
        "name": "hammer",
        "shape": "compound",
        "mass": None,
        "friction": 0.5,
        "com": [0.0, 0.0, 0.06],
        "parts": [
            {"shape": "cylinder", "size": [0.012, 0.08], "pos": [0, 0, 0]},
            {"shape": "box", "size": [0.045, 0.013, 0.016], "pos": [0, 0, 0.08]},
        ],
    },
    {
        "name": "plush_toy",
        "shape": "ellipsoid",
        "size": [0.04, 0.035, 0.05],
        "mass": None,
        "friction": 0.9,
        "softness": softness_of(MODULUS_PA["stuffed_animal"]),
    },
    {
        "name": "slippery_bottle",
        "shape": "cylinder",
        "size": [0.03, 0.08],
        "mass": None,
        "friction": 0.15,
    },
    {
        "name": "small_die",
        "shape": "box",
        "size": [0.011, 0.011, 0.011],
        "mass": None,
        "friction": 0.4,
    },
    {
        "name": "rubber_duck",
        "shape": "compound",
        "mass": None,
        "friction": 0.8,
        "softness": softness_of(MODULUS_PA["rubber_toy"]),
        "parts": [
            {"shape": "ellipsoid", "size": [0.04, 0.03, 0.025], "pos": [0, 0, 0]},
            {"shape": "sphere", "size": [0.02], "pos": [0.02, 0, 0.035]},
        ],
    },
    {
        "name": "mug",
        "shape": "compound",
        "mass": None,
        "friction": 0.5,
        "com": [0.012, 0.0, -0.02],
        "parts": [
            {"shape": "cylinder", "size": [0.04, 0.045], "pos": [0, 0, 0]},
            {"shape": "box", "size": [0.008, 0.012, 0.028], "pos": [0.048, 0, 0]},
        ],
    },
    {
        "name": "marker",
        "shape": "compound",
        "mass": None,
        "friction": 0.4,
        "parts": [{"shape": "capsule", "size": [0.008, 0.05], "pos": [0, 0, 0], "quat": LYING}],
    },
    {
        "name": "rock",
        "shape": "mesh",
        "mass": None,
        "friction": 0.3,
        "mesh": None,
    },
    {
        "name": "glue_stick",
        "shape": "cylinder",
        "size": [0.01, 0.05],
        "mass": None,
        "friction": 0.25,
    },
    {
        "name": "top_heavy_can",
        "shape": "cylinder",
        "size": [0.033, 0.065],
        "mass": None,
        "friction": 0.35,
        "com": [0.01, 0.0, 0.04],
    },
    {
        "name": "stress_ball",
        "shape": "sphere",
        "size": [0.025],
        "mass": None,
        "friction": 0.8,
        "softness": softness_of(MODULUS_PA["squishy_toy"]),
    },
]
# The meshes of the test objects that are meshes (the rock's is drawn from the set's stream)
MESHES = {
    "lotion_bottle": lambda rng: frustum_mesh(0.03, 0.022, 0.07, 48),
    "paper_cup": lambda rng: frustum_mesh(0.025, 0.035, 0.045, 48),
    "rock": lambda rng: rock_mesh(rng, np.array([0.04, 0.03, 0.03])),
}


def _test_objects(
    spec: list[dict], masses_g: list[int], rng: np.random.Generator, out: Path
) -> list[dict]:
    objs = copy.deepcopy(spec)
    for o, grams in zip(objs, masses_g, strict=True):
        o["mass"] = grams / 1000
        if "mesh" in o:
            o["mesh"] = write_mesh(MESHES[o["name"]](rng), o["name"], out)
    return _finish(objs, rng)


def easy_objects(rng: np.random.Generator, out: Path = ASSETS) -> list[dict]:
    return _test_objects(EASY, EASY_MASSES_G, rng, out)


def hard_objects(rng: np.random.Generator, out: Path = ASSETS) -> list[dict]:
    return _test_objects(HARD, HARD_MASSES_G, rng, out)


def name_colour(name: str) -> list[float]:
    """Each object's colour from its own name's stream: editing a list moves none."""
    return colour(np.random.default_rng([2018, name_seed(name)]))


def set_text(objects: list[dict], header: str, tool: str = TOOL) -> str:
    """An object set's YAML file, headed by what it is and the tool that wrote it."""
    text = yaml.safe_dump({"objects": objects}, sort_keys=False, default_flow_style=None)
    return f"# {header}\n# Generated by {tool}.\n" + text


def write_builtin_sets(out: Path = ASSETS) -> None:
    """train.yaml, easy.yaml and hard.yaml (and their meshes) into ``out``."""
    (out / "meshes").mkdir(parents=True, exist_ok=True)

    def dump(name: str, objects: list[dict], header: str) -> None:
        (out / f"{name}.yaml").write_text(set_text(objects, header))

    train = household_objects()
    for obj in train:
        obj["rgba"] = name_colour(obj["name"])
    dump(
        "train",
        train,
        f"{len(train)} household training objects with published sizes and "
        "masses (regrasp.sim.catalog.household).",
    )
    dump(
        "easy",
        easy_objects(np.random.default_rng([2018, 1]), out),
        "11 'Easy' test objects with the paper's masses.",
    )
    dump(
        "hard",
        hard_objects(np.random.default_rng([2018, 2]), out),
        "11 'Hard' test objects with the paper's masses.",
    )
