"""Write docs/objects/rulebook.yaml: 11 objects no one tuned for, at sizes and masses a rule
book or a datasheet fixes, for checking a model on objects outside every built-in set.

    python -m regrasp.sim.catalog     # or: make objects (with the built-in sets)

None of these objects is in `train`, `easy` or `hard`, and none was looked at while the
world, the policies or their options were built: they were chosen after the fact, for having
a published size and mass, as the household objects were. Sizes and masses (the middle of a
rule's range where it gives one):
- table tennis ball: 40 mm, 2.7 g (ITTF Handbook, 2.3 The ball).
- squash ball: 40 mm, 24 g (World Squash, ball specification: 40.0 +- 0.5 mm, 24 +- 1 g).
- billiard ball: 57.15 mm (2 1/4 in), 163 g (WPA equipment specifications: 5.5-6 oz).
- field hockey ball: 73 mm, 160 g (FIH Rules of Hockey, ball: 224-235 mm around, 156-163 g).
- lacrosse ball: 63.7 mm, 145 g (World Lacrosse: 62.7-64.7 mm, 140-149 g; solid rubber).
- petanque boule: 75 mm, 725 g (FIPJP official rules, article 2: 70.5-80 mm, 650-800 g;
  steel).
- croquet ball: 92 mm (3 5/8 in), 454 g (1 lb; WCF rules of association croquet).
- C, AA and AAA cells: 26.2 x 50.0, 14.5 x 50.5 and 10.5 x 44.5 mm (IEC 60086-2, LR14, LR6,
  LR03), 66, 23 and 11.5 g (Energizer E93, E91, E92 datasheets, typical weight); the 9 V
  block: 48.5 x 26.5 x 17.5 mm (IEC 6LR61), 45.6 g (Energizer 522), put down on its side.
Friction and softness follow the training objects' rules by material
(``regrasp.sim.catalog.household``): smooth plastic 0.37 (the balls of plastic or resin and the
cells' plastic wrap; the billiard ball takes the hard balls' 0.25, the boule steel's 0.23),
rubber balls 1.1 with the rubber ball's Young's modulus (7e5 Pa); cells taller than three
diameters lie, as anyone puts them down. Colours are drawn from each name, independently of
every physical property.
"""

from __future__ import annotations

from pathlib import Path

from regrasp.sim.catalog.household import RUBBER_BALL_PA, household_object
from regrasp.sim.catalog.sets import name_colour, set_text

# in a source checkout: docs/objects/rulebook.yaml
RULEBOOK = Path(__file__).resolve().parents[4] / "docs" / "objects" / "rulebook.yaml"

# (name, kind, dimensions in mm, mass in g, material, measured friction, Young's modulus in Pa)
ROWS = [
    ("table_tennis_ball", "sphere", (40,), 2.7, "plastic", None, None),
    ("squash_ball", "sphere", (40,), 24, "foam", None, RUBBER_BALL_PA),
    ("billiard_ball", "sphere", (57.15,), 163, "hard_ball", None, None),
    ("field_hockey_ball", "sphere", (73,), 160, "plastic", None, None),
    ("lacrosse_ball", "sphere", (63.7,), 145, "foam", None, RUBBER_BALL_PA),
    ("petanque_boule", "sphere", (75,), 725, "metal", None, None),
    ("croquet_ball", "sphere", (92,), 454, "plastic", None, None),
    ("c_cell", "cyl", (26.2, 50.0), 66, "plastic", None, None),
    ("aa_cell", "cyl", (14.5, 50.5), 23, "plastic", None, None),
    ("aaa_cell", "cyl", (10.5, 44.5), 11.5, "plastic", None, None),
    ("nine_volt_battery", "box", (48.5, 26.5, 17.5), 45.6, "plastic", None, None),
]


def rulebook_objects() -> list[dict]:
    objects = [household_object(row) for row in ROWS]
    for obj in objects:
        obj["rgba"] = name_colour(obj["name"])
    return objects


def rulebook_yaml() -> str:
    return set_text(
        rulebook_objects(),
        "11 objects at rule-book and datasheet sizes and masses, in no built-in set.",
    )


def write_rulebook(path: Path = RULEBOOK) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(rulebook_yaml())
