"""The training set: real household objects with their published sizes and masses.

Rows of ``../shared/reference/household_objects.csv`` (its ``set,id`` in each entry's comment):
the YCB object set's published dimensions and masses (Calli et al. 2015) and 21 objects from a
thesis table (T4.1) that also measured their static friction. Kept: what a 110 mm parallel
gripper can take from the side, that rests in the workspace and is not flat (keys, cards),
deformable (chain, shirt), tiny (nails, washers) or wholly clear (the wine glass: invisible to
the front camera, docs/sim.md), nor wider than 100 mm (the coffee can, 102 mm, and the largest
stacking cup, 100 mm, leave the open fingers 4-5 mm a side, less than the cylinder fit's
error). Shapes are primitives or compounds of primitives at the published sizes; objects
taller than 22 cm (the home height clears 22 cm) and cylinders longer than three diameters
(markers, pencils: put down lying, as anyone puts them down) lie.

Friction: the thesis' measured static friction for its own objects; for YCB objects the mean
of the thesis' measurements for the same material (paper and card 0.38: tissue pack 0.35,
matchbox 0.48, chocolate bar 0.30; plastic 0.37: toy cube 0.31, sharpener 0.44, remote 0.40,
board marker 0.44, voltage tester 0.26, cup 0.40; metal 0.23: can; wood 0.31: folding rule,
pencil; felt-covered rubber balls 0.79: tennis ball; hard balls 0.25: golf ball; foam and soft
rubber 1.1: eraser; glass and glazed ceramic 0.30: light bulb). The thesis' gripper surface
is not stated: these are object-against-finger values of one real gripper, not of silicone
gel. Softness from Young's moduli (GelSight-lab/TactileEstimateModulus,
data/dataset_objects_and_compliance.csv; regrasp.sim.compliance.softness_of): foam 3e5 Pa (its
foam banana), the dry sponge 4.5e5, rubber balls 7e5 (its rubber ball; the tennis balls' and
racquetball's hollow shells are softer still), erasers 2.3e6 (its erasers' median); the paper
ball has no published modulus and takes foam's; the rest (the softball's cork core included)
rigid. Centres of mass: uniform density over a
compound's parts. Depth material: metal, glass and smooth plastic glossy, the rest matte.
"""

from __future__ import annotations

import numpy as np

from regrasp.sim.compliance import softness_of

FRICTION = {
    "paper": 0.38,
    "plastic": 0.37,
    "metal": 0.23,
    "wood": 0.31,
    "felt": 0.79,
    "hard_ball": 0.25,
    "foam": 1.1,
    "glass": 0.30,
}
MODULUS_PA = {"foam": 3.0e5}  # by material, where a row gives none
RUBBER_BALL_PA = 6.99e5  # its rubber ball
GLOSSY = {"plastic", "metal", "hard_ball"}
MAX_STANDING_M = 0.22
LYING_X = [0.7071068, 0.0, 0.7071068, 0.0]  # an authored z axis turned onto x

# (name, kind, dimensions in mm, mass in g, material, measured friction or None,
#  Young's modulus in Pa or None)
# kinds: cyl (diameter, height), box (x, y, z; z up), sphere (diameter), ellipsoid (x, y, z
# full lengths), mug (diameter, height), bottle (diameter, height), bulb (diameter, length),
# screwdriver (handle diameter, length).
ROWS = [
    ("chips_can", "cyl", (75, 250), 205, "paper", None, None),  # YCB 001
    ("cracker_box", "box", (60, 158, 210), 411, "paper", None, None),  # YCB 003
    ("sugar_box", "box", (38, 89, 175), 514, "paper", None, None),  # YCB 004
    ("soup_can", "cyl", (66, 101), 349, "metal", None, None),  # YCB 005
    ("mustard_bottle", "box", (50, 85, 175), 603, "plastic", None, None),  # YCB 006
    ("tuna_can", "cyl", (85, 33), 171, "metal", None, None),  # YCB 007
    ("pudding_box", "box", (35, 110, 89), 187, "paper", None, None),  # YCB 008
    ("gelatin_box", "box", (28, 85, 73), 97, "paper", None, None),  # YCB 009
    ("potted_meat_can", "box", (50, 97, 82), 370, "metal", None, None),  # YCB 010
    ("banana", "capsule", (36, 190), 66, "plastic", None, None),  # YCB 011
    ("strawberry", "ellipsoid", (43.8, 43.8, 55), 18, "plastic", None, None),  # YCB 012
    ("apple", "sphere", (75,), 68, "plastic", None, None),  # YCB 013
    ("lemon", "ellipsoid", (54, 54, 68), 29, "plastic", None, None),  # YCB 014
    ("peach", "sphere", (59,), 33, "plastic", None, None),  # YCB 015
    ("pear", "ellipsoid", (66.2, 66.2, 100), 49, "plastic", None, None),  # YCB 016
    ("orange", "sphere", (73,), 47, "plastic", None, None),  # YCB 017
    ("plum", "sphere", (52,), 25, "plastic", None, None),  # YCB 018
    ("bleach_bottle", "box", (98, 65, 250), 1131, "plastic", None, None),  # YCB 021
    ("mug_ycb", "mug", (80, 82), 118, "metal", None, None),  # YCB 025 (enamelled metal)
    ("dobie_sponge", "box", (114, 72, 14), 6.2, "foam", None, 4.5e5),  # YCB 026
    ("fork", "box", (198, 20, 14), 34, "metal", None, None),  # YCB 030
    ("spoon", "box", (195, 20, 14), 30, "metal", None, None),  # YCB 031
    ("knife", "box", (215, 20, 14), 31, "metal", None, None),  # YCB 032
    ("wood_block", "box", (85, 85, 200), 729, "wood", None, None),  # YCB 036
    ("padlock", "box", (47, 24, 65), 208, "metal", None, None),  # YCB 038
    ("large_marker", "cyl", (18, 121), 15.8, "plastic", None, None),  # YCB 040
    ("small_marker", "cyl", (8, 135), 8.2, "plastic", None, None),  # YCB 041
    ("phillips_screwdriver", "screwdriver", (31, 215), 97, "plastic", None, None),  # YCB 043
    ("flat_screwdriver", "screwdriver", (31, 215), 98.4, "plastic", None, None),  # YCB 044
    ("softball", "sphere", (96,), 191, "felt", None, None),  # YCB 054
    ("baseball", "sphere", (80,), 138, "felt", None, None),  # YCB 055
    ("tennis_ball_ycb", "sphere", (64.7,), 58, "felt", None, RUBBER_BALL_PA),  # YCB 056
    ("racquetball", "sphere", (55.3,), 41, "felt", None, RUBBER_BALL_PA),  # YCB 057
    ("golf_ball_ycb", "sphere", (42.7,), 46, "hard_ball", None, None),  # YCB 058
    ("foam_brick", "box", (50, 75, 50), 28, "foam", None, None),  # YCB 061
    ("dice", "box", (16.2, 16.2, 16.2), 5.2, "plastic", None, None),  # YCB 062
    ("stacking_cup_a", "cyl", (55, 60), 13, "plastic", None, None),  # YCB 065-a
    ("stacking_cup_b", "cyl", (60, 62), 14, "plastic", None, None),  # YCB 065-b
    ("stacking_cup_c", "cyl", (65, 64), 17, "plastic", None, None),  # YCB 065-c
    ("stacking_cup_d", "cyl", (70, 66), 19, "plastic", None, None),  # YCB 065-d
    ("stacking_cup_e", "cyl", (75, 68), 21, "plastic", None, None),  # YCB 065-e
    ("stacking_cup_f", "cyl", (80, 70), 26, "plastic", None, None),  # YCB 065-f
    ("stacking_cup_g", "cyl", (85, 72), 28, "plastic", None, None),  # YCB 065-g
    ("stacking_cup_h", "cyl", (90, 74), 31, "plastic", None, None),  # YCB 065-h
    ("stacking_cup_i", "cyl", (95, 76), 35, "plastic", None, None),  # YCB 065-i
    ("wood_cube", "box", (26, 26, 26), 10.8, "wood", None, None),  # YCB 070
    ("rubiks_cube", "box", (57, 57, 57), 94, "plastic", None, None),  # YCB 077
    ("adhesive_tape", "cyl", (61.7, 26.0), 24.6, "plastic", 0.39, None),  # T4.1 1
    ("toy_cube", "box", (31, 31, 31), 12.2, "plastic", 0.31, None),  # T4.1 3
    ("can", "cyl", (65.8, 115.6), 368.0, "metal", 0.23, None),  # T4.1 4
    ("tissue_pack", "box", (107, 53, 25), 25.7, "paper", 0.35, None),  # T4.1 5
    ("tennis_ball", "sphere", (66,), 58.4, "felt", 0.79, RUBBER_BALL_PA),  # T4.1 6
    ("paper_ball", "ellipsoid", (68, 58, 46), 5.0, "paper", 0.75, 3.0e5),  # T4.1 7
    ("sharpener", "box", (36.6, 36.6, 57), 24.4, "plastic", 0.44, None),  # T4.1 8
    ("remote_control", "box", (165, 50, 40), 145.9, "plastic", 0.40, None),  # T4.1 9
    ("cup", "mug", (65, 85), 236.4, "plastic", 0.40, None),  # T4.1 10
    ("board_marker", "cyl", (17.8, 140), 16.8, "plastic", 0.44, None),  # T4.1 11
    ("tea_light", "cyl", (38, 16.5), 13.5, "metal", 0.30, None),  # T4.1 12
    ("golf_ball", "sphere", (42.7,), 45.7, "hard_ball", 0.25, None),  # T4.1 13
    ("matchbox", "box", (52, 37, 13.5), 7.2, "paper", 0.48, None),  # T4.1 14
    ("light_bulb", "bulb", (60.4, 103.5), 28.3, "glass", 0.30, None),  # T4.1 15
    ("chocolate_bar", "box", (101, 30.5, 22), 55.7, "paper", 0.30, None),  # T4.1 16
    ("folding_rule", "box", (235, 16.4, 39), 101.4, "wood", 0.31, None),  # T4.1 17
    ("voltage_tester", "cyl", (16.2, 139.3), 16.9, "plastic", 0.26, None),  # T4.1 18
    ("eraser", "box", (49, 10.3, 24.2), 17.9, "foam", 1.1, 2.3e6),  # T4.1 19
    ("pencil", "cyl", (7.2, 175), 4.4, "wood", 0.30, None),  # T4.1 20
]


def _r(values) -> list[float]:
    return [round(float(v), 4) for v in values]


def _cylinder_part(diameter_mm: float, length_mm: float, pos=(0, 0, 0), lying=False) -> dict:
    part = {"shape": "cylinder", "size": _r([diameter_mm / 2000, length_mm / 2000]), "pos": _r(pos)}
    if lying:
        part["quat"] = LYING_X
    return part


def _volume(part: dict) -> float:
    s = part["size"]
    if part["shape"] == "cylinder":
        return np.pi * s[0] ** 2 * 2 * s[1]
    if part["shape"] == "sphere":
        return 4 / 3 * np.pi * s[0] ** 3
    return 8 * s[0] * s[1] * s[2]


def _compound(kind: str, d: tuple) -> list[dict]:
    if kind == "mug":  # a cylinder and a handle beside it
        r, h = d[0] / 2000, d[1] / 2000
        return [
            _cylinder_part(d[0], d[1]),
            {"shape": "box", "size": _r([0.006, 0.01, h * 0.6]), "pos": _r([r + 0.006, 0, 0])},
        ]
    if kind == "bulb":  # a glass sphere on an E27 screw base (27 mm), lying along x
        length, diameter = d[1] / 1000, d[0] / 1000
        base = length - diameter
        return [
            {
                "shape": "sphere",
                "size": _r([diameter / 2]),
                "pos": _r([-length / 2 + diameter / 2, 0, 0]),
            },
            _cylinder_part(27, base * 1000, (length / 2 - base / 2, 0, 0), True),
        ]
    # a screwdriver lying: a handle (40% of the length) and a 6 mm shaft
    handle = 0.4 * d[1] / 1000
    shaft = d[1] / 1000 - handle
    return [
        _cylinder_part(d[0], handle * 1000, (-shaft / 2, 0, 0), True),
        _cylinder_part(6, shaft * 1000, (handle / 2, 0, 0), True),
    ]


def household_object(row: tuple) -> dict:
    name, kind, d, mass_g, material, measured, modulus_pa = row
    obj: dict = {"name": name}
    if kind in ("cyl", "capsule"):
        lying = kind == "capsule" or d[1] / 1000 > MAX_STANDING_M or d[1] > 3 * d[0]
        if kind == "capsule":
            part = {
                "shape": "capsule",
                "size": _r([d[0] / 2000, (d[1] - d[0]) / 2000]),
                "pos": [0, 0, 0],
                "quat": LYING_X,
            }
        else:
            part = _cylinder_part(d[0], d[1], lying=lying)
        if lying:
            obj.update(shape="compound", parts=[part])
        else:
            obj.update(shape="cylinder", size=part["size"])
    elif kind == "box":  # too tall: laid down on its largest face
        size = sorted(d, reverse=True) if d[2] / 1000 > MAX_STANDING_M else list(d)
        obj.update(shape="box", size=_r(np.asarray(size) / 2000))
    elif kind == "sphere":
        obj.update(shape="sphere", size=_r([d[0] / 2000]))
    elif kind == "ellipsoid":
        obj.update(shape="ellipsoid", size=_r(np.asarray(d) / 2000))
    else:
        parts = _compound(kind, d)
        obj.update(shape="compound", parts=parts)
    obj["mass"] = round(mass_g / 1000, 5)
    obj["friction"] = measured if measured is not None else FRICTION[material]
    modulus_pa = modulus_pa or MODULUS_PA.get(material)
    if modulus_pa:
        obj["softness"] = softness_of(modulus_pa)
    if obj["shape"] == "compound" and len(obj["parts"]) > 1:
        obj["com"] = _r(_centre_of_mass(obj["parts"]))
    if material in GLOSSY or material == "glass":
        obj["material"] = "glossy"
    return obj


def _centre_of_mass(parts: list[dict]) -> np.ndarray:
    """Uniform density over the parts, as an offset from the parts' bounding-box centre."""
    vols = np.array([_volume(p) for p in parts])
    pos = np.array([p["pos"] for p in parts], dtype=float)
    com = (vols[:, None] * pos).sum(axis=0) / vols.sum()
    lo, hi = _bounds(parts)
    return com - (lo + hi) / 2


def _bounds(parts: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    from regrasp.sim.objects import ObjectSpec, PartSpec

    specs = tuple(
        PartSpec(p["shape"], tuple(p["size"]), tuple(p["pos"]), tuple(p.get("quat", (1, 0, 0, 0))))
        for p in parts
    )
    return ObjectSpec("parts", "compound", (), 1.0, 1.0, parts=specs).bounds_m()


def household_objects() -> list[dict]:
    return [household_object(row) for row in ROWS]
