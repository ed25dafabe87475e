"""Write the built-in object sets (train, easy, hard) and their meshes, deterministically.

    python tools/make_object_sets.py     # or: make objects

Train objects are drawn at random over shapes, sizes, masses, friction, softness and centre of
mass; colours are drawn independently of every physical property (colour is not a label).
Easy and hard use the paper's test masses; "hard" objects are compliant, small, irregular,
slippery or have an off-centre mass.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh
import yaml

OUT = Path(__file__).resolve().parents[1] / "src/regrasp/sim/assets/objects"
EASY_MASSES_G = [215, 160, 40, 125, 125, 65, 135, 30, 380, 140, 10]
HARD_MASSES_G = [230, 120, 195, 50, 70, 85, 38, 165, 65, 340, 110]
N_TRAIN = 70
LYING = [0.7071068, 0.0, 0.7071068, 0.0]  # z axis turned onto x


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


def write_mesh(mesh: trimesh.Trimesh, name: str) -> str:
    # Centre on the bounding box: the object frame is the bounding-box centre.
    lo, hi = mesh.bounds
    mesh = mesh.copy()
    mesh.apply_translation(-(lo + hi) / 2)
    rel = f"meshes/{name}.obj"
    mesh.export(OUT / rel, file_type="obj")
    return rel


def colour(rng: np.random.Generator) -> list[float]:
    return r3([*rng.uniform(0.1, 0.95, size=3), 1.0])


def train_object(i: int, rng: np.random.Generator) -> dict:
    kinds = ["box", "cylinder", "sphere", "capsule", "ellipsoid", "mesh", "compound"]
    kind = kinds[i % len(kinds)]
    w = rng.uniform(0.015, 0.042)  # half-width across the grasp (m)
    h = rng.uniform(0.02, 0.11)  # half-height (m)
    obj: dict = {"name": f"{kind}_{i:02d}", "shape": kind}
    if kind == "box":
        obj["size"] = r3([rng.uniform(0.015, 0.045), w, h])
    elif kind == "cylinder":
        obj["size"] = r3([w, h])
    elif kind == "sphere":
        obj["size"] = r3([rng.uniform(0.02, 0.042)])
    elif kind == "capsule":  # lying along x: a capsule on its rounded end falls over
        obj["shape"] = "compound"
        obj["parts"] = [
            {
                "shape": "capsule",
                "size": r3([min(w, 0.03), rng.uniform(0.02, 0.05)]),
                "pos": [0, 0, 0],
                "quat": LYING,
            }
        ]
    elif kind == "ellipsoid":
        obj["size"] = r3([rng.uniform(0.02, 0.045), w, h])
    elif kind == "mesh":
        style = rng.choice(["frustum", "prism", "rock"])
        if style == "frustum":
            mesh = frustum_mesh(w, w * rng.uniform(0.4, 1.3), h, sections=48)
        elif style == "prism":
            mesh = frustum_mesh(w, w, h, sections=int(rng.choice([3, 5, 6, 8])))
        else:
            mesh = rock_mesh(rng, np.array([rng.uniform(0.02, 0.045), w, min(h, 0.06)]))
        obj["mesh"] = write_mesh(mesh, obj["name"])
    else:
        obj["parts"] = compound_parts(rng, w, h)
    mass_g = float(np.exp(rng.uniform(np.log(10), np.log(400))))
    obj["mass"] = round(mass_g / 1000, 4)
    obj["friction"] = round(float(rng.uniform(0.2, 1.2)), 3)
    if rng.random() < 0.3:
        obj["softness"] = round(float(rng.uniform(0.1, 0.9)), 3)
    if rng.random() < 0.3:
        obj["com"] = r3(rng.uniform(-1, 1, size=3) * np.array([0.4 * w, 0.4 * w, 0.5 * h]))
    obj["rgba"] = colour(rng)
    return obj


def compound_parts(rng: np.random.Generator, w: float, h: float) -> list[dict]:
    style = rng.choice(["mug", "bottle", "dumbbell", "tee"])
    if style == "mug":
        return [
            {"shape": "cylinder", "size": r3([w, h]), "pos": [0, 0, 0]},
            {"shape": "box", "size": r3([0.006, 0.012, h * 0.6]), "pos": r3([w + 0.006, 0, 0])},
        ]
    if style == "bottle":
        neck = min(w * 0.45, 0.015)
        return [
            {"shape": "cylinder", "size": r3([w, h * 0.7]), "pos": r3([0, 0, -h * 0.3])},
            {"shape": "cylinder", "size": r3([neck, h * 0.3]), "pos": r3([0, 0, h * 0.7])},
        ]
    if style == "dumbbell":
        r = min(w, 0.03)
        return [
            {"shape": "sphere", "size": r3([r]), "pos": r3([0, 0, -h])},
            {"shape": "cylinder", "size": r3([r * 0.4, h]), "pos": [0, 0, 0]},
            {"shape": "sphere", "size": r3([r]), "pos": r3([0, 0, h])},
        ]
    return [
        {"shape": "box", "size": r3([0.01, w, h]), "pos": [0, 0, 0]},
        {"shape": "box", "size": r3([0.035, w, 0.01]), "pos": r3([0, 0, h + 0.01])},
    ]


# What the test objects are made of, for the depth camera (regrasp.sim.depth_sensor): glazed
# ceramic, metal, glass and smooth plastic are glossy; paper, card, foam, cloth, wood and stone
# matte. None is `transparent`: a wholly clear object is invisible to the front camera from
# its 30 degree elevation (no Fresnel return reaches it), while the paper's Kinect did find
# the water bottle (its label and cap) and the spice jar (its contents). Training objects are
# random primitives: matte.
MATERIAL = {
    "green_tea_cup": "glossy", "soda_can": "glossy", "tennis_tin": "glossy",
    "spice_jar": "glossy", "water_bottle": "glossy", "lotion_bottle": "glossy",
    "slippery_bottle": "glossy", "rubber_duck": "glossy", "mug": "glossy", "marker": "glossy",
    "glue_stick": "glossy", "top_heavy_can": "glossy",
}  # fmt: skip


def easy_objects(rng: np.random.Generator) -> list[dict]:
    m = [g / 1000 for g in EASY_MASSES_G]
    objs = [
        {
            "name": "green_tea_cup",
            "shape": "cylinder",
            "size": [0.035, 0.05],
            "mass": m[0],
            "friction": 0.8,
        },
        {
            "name": "soda_can",
            "shape": "cylinder",
            "size": [0.033, 0.061],
            "mass": m[1],
            "friction": 0.6,
        },
        {
            "name": "foam_block",
            "shape": "box",
            "size": [0.03, 0.025, 0.04],
            "mass": m[2],
            "friction": 1.0,
            "softness": 0.3,
        },
        {
            "name": "snack_box",
            "shape": "box",
            "size": [0.02, 0.035, 0.07],
            "mass": m[3],
            "friction": 0.7,
        },
        {
            "name": "tennis_tin",
            "shape": "cylinder",
            "size": [0.037, 0.08],
            "mass": m[4],
            "friction": 0.7,
        },
        {"name": "toy_ball", "shape": "sphere", "size": [0.035], "mass": m[5], "friction": 0.9},
        {
            "name": "spice_jar",
            "shape": "cylinder",
            "size": [0.025, 0.05],
            "mass": m[6],
            "friction": 0.6,
        },
        {
            "name": "sponge",
            "shape": "box",
            "size": [0.045, 0.03, 0.02],
            "mass": m[7],
            "friction": 1.1,
            "softness": 0.5,
        },
        {
            "name": "water_bottle",
            "shape": "compound",
            "mass": m[8],
            "friction": 0.6,
            "parts": [
                {"shape": "cylinder", "size": [0.032, 0.07], "pos": [0, 0, -0.02]},
                {"shape": "cylinder", "size": [0.014, 0.02], "pos": [0, 0, 0.07]},
            ],
        },
        {
            "name": "lotion_bottle",
            "shape": "mesh",
            "mass": m[9],
            "friction": 0.6,
            "mesh": write_mesh(frustum_mesh(0.03, 0.022, 0.07, 48), "lotion_bottle"),
        },
        {
            "name": "paper_cup",
            "shape": "mesh",
            "mass": m[10],
            "friction": 0.7,
            "mesh": write_mesh(frustum_mesh(0.025, 0.035, 0.045, 48), "paper_cup"),
        },
    ]
    for o in objs:
        o["rgba"] = colour(rng)
        if o["name"] in MATERIAL:
            o["material"] = MATERIAL[o["name"]]
    return objs


def hard_objects(rng: np.random.Generator) -> list[dict]:
    m = [g / 1000 for g in HARD_MASSES_G]
    objs = [
        {
            "name": "hammer",
            "shape": "compound",
            "mass": m[0],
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
            "mass": m[1],
            "friction": 0.9,
            "softness": 0.9,
        },
        {
            "name": "slippery_bottle",
            "shape": "cylinder",
            "size": [0.03, 0.08],
            "mass": m[2],
            "friction": 0.15,
        },
        {
            "name": "small_die",
            "shape": "box",
            "size": [0.011, 0.011, 0.011],
            "mass": m[3],
            "friction": 0.4,
        },
        {
            "name": "rubber_duck",
            "shape": "compound",
            "mass": m[4],
            "friction": 0.8,
            "softness": 0.7,
            "parts": [
                {"shape": "ellipsoid", "size": [0.04, 0.03, 0.025], "pos": [0, 0, 0]},
                {"shape": "sphere", "size": [0.02], "pos": [0.02, 0, 0.035]},
            ],
        },
        {
            "name": "mug",
            "shape": "compound",
            "mass": m[5],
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
            "mass": m[6],
            "friction": 0.4,
            "parts": [{"shape": "capsule", "size": [0.008, 0.05], "pos": [0, 0, 0], "quat": LYING}],
        },
        {
            "name": "rock",
            "shape": "mesh",
            "mass": m[7],
            "friction": 0.3,
            "mesh": write_mesh(rock_mesh(rng, np.array([0.04, 0.03, 0.03])), "rock"),
        },
        {
            "name": "glue_stick",
            "shape": "cylinder",
            "size": [0.01, 0.05],
            "mass": m[8],
            "friction": 0.25,
        },
        {
            "name": "top_heavy_can",
            "shape": "cylinder",
            "size": [0.033, 0.065],
            "mass": m[9],
            "friction": 0.35,
            "com": [0.01, 0.0, 0.04],
        },
        {
            "name": "stress_ball",
            "shape": "sphere",
            "size": [0.025],
            "mass": m[10],
            "friction": 0.8,
            "softness": 0.9,
        },
    ]
    for o in objs:
        o["rgba"] = colour(rng)
        if o["name"] in MATERIAL:
            o["material"] = MATERIAL[o["name"]]
    return objs


def dump(name: str, objects: list[dict], header: str) -> None:
    text = yaml.safe_dump({"objects": objects}, sort_keys=False, default_flow_style=None)
    (OUT / f"{name}.yaml").write_text(
        f"# {header}\n# Generated by tools/make_object_sets.py.\n" + text
    )


def main() -> None:
    (OUT / "meshes").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(2018)
    dump(
        "train",
        [train_object(i, rng) for i in range(N_TRAIN)],
        f"{N_TRAIN} training objects over shapes, sizes, masses, friction, softness, COM.",
    )
    dump("easy", easy_objects(rng), "11 'Easy' test objects with the paper's masses.")
    dump("hard", hard_objects(rng), "11 'Hard' test objects with the paper's masses.")


if __name__ == "__main__":
    main()
