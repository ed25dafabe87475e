"""Object library: built-in sets and YAML validation with errors that name object and field."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from regrasp.sim.object_schema import parse_object_set
from regrasp.sim.objects import ObjectSpecError, load_object_set

EASY_MASSES_G = [215, 160, 40, 125, 125, 65, 135, 30, 380, 140, 10]
HARD_MASSES_G = [230, 120, 195, 50, 70, 85, 38, 165, 65, 340, 110]


def test_builtin_sets_sizes_masses_and_disjoint():
    train, easy, hard = (load_object_set(s) for s in ("train", "easy", "hard"))
    assert len(train) >= 65 and len(easy) == 11 and len(hard) == 11
    assert [round(o.mass_kg * 1000) for o in easy.objects] == EASY_MASSES_G
    assert [round(o.mass_kg * 1000) for o in hard.objects] == HARD_MASSES_G
    names = [set(s.names()) for s in (train, easy, hard)]
    assert not (names[0] & names[1]) and not (names[0] & names[2]) and not (names[1] & names[2])
    assert "green_tea_cup" in names[1]


def test_train_set_varies_what_matters():
    """The household objects span the paper's variety: shapes, 4 g to 1.1 kg, the measured
    friction range (metal 0.23 .. foam 1.1), soft things, off-centre masses."""
    train = load_object_set("train")
    assert len(train) >= 65  # the paper: more than 65 household objects
    shapes = {o.shape for o in train.objects}
    assert {"box", "cylinder", "sphere", "ellipsoid", "compound"} <= shapes
    masses = np.array([o.mass_kg for o in train.objects])
    frictions = np.array([o.friction for o in train.objects])
    assert masses.min() < 0.01 and masses.max() > 1.0
    assert frictions.min() < 0.25 and frictions.max() > 1.0
    assert sum(o.softness > 0 for o in train.objects) >= 5
    assert sum(np.any(np.abs(o.com_m) > 0) for o in train.objects) >= 3
    # Everything must fit the 110 mm opening in some orientation.
    assert all(2 * min(o.half_extents_m()[:2]) < 0.1 for o in train.objects)


def test_colour_is_not_a_label():
    """Mass, friction and COM must not be readable from the colour of an object."""
    objs = load_object_set("train").objects
    rgb = np.array([o.color[:3] for o in objs])
    props = {
        "mass": np.log([o.mass_kg for o in objs]),
        "friction": np.array([o.friction for o in objs]),
        "com": np.array([np.linalg.norm(o.com_m) for o in objs]),
    }
    for name, values in props.items():
        for channel in range(3):
            r = np.corrcoef(values, rgb[:, channel])[0, 1]
            assert abs(r) < 0.4, f"colour channel {channel} correlates with {name} (r={r:.2f})"


def test_hard_objects_are_hard():
    for o in load_object_set("hard").objects:
        reasons = [
            o.softness >= 0.5,
            min(o.half_extents_m()) <= 0.015,
            o.shape in ("mesh", "compound"),
            o.friction <= 0.3,
            bool(np.any(np.abs(o.com_m) > 0)),
        ]
        assert any(reasons), f"{o.name} is not compliant, small, irregular, slippery or off-centre"


def _yaml(body: str) -> str:
    return "objects:\n" + body


@pytest.mark.parametrize(
    "body, match",
    [
        (
            "  - {name: a, shape: box, size: [0.01, 0.01, 0.01], friction: 0.5}\n",
            r"object 'a' \(#0\): field 'mass': is required",
        ),
        (
            "  - {name: a, shape: box, size: [0.01, 0.01, 0.01], mass: -1, friction: 0.5}\n",
            r"object 'a' \(#0\): field 'mass': must be >= 0.001",
        ),
        (
            "  - {name: a, shape: cone, size: [0.01], mass: 1, friction: 0.5}\n",
            r"field 'shape': must be one of box \| cylinder",
        ),
        (
            "  - {name: a, shape: box, size: [0.01, 0.01], mass: 1, friction: 0.5}\n",
            r"field 'size': must be a list of 3 numbers",
        ),
        (
            "  - {name: a, shape: sphere, size: [0.0], mass: 1, friction: 0.5}\n",
            r"field 'size\[0\]': must be > 0",
        ),
        (
            "  - {name: a, shape: sphere, size: [0.02], mass: 1, friction: 0.5, softness: 1.5}\n",
            r"field 'softness': must be <= 1",
        ),
        (
            "  - {name: a, shape: sphere, size: [0.02], mass: 1, friction: .nan}\n",
            r"field 'friction': must be finite",
        ),
        (
            "  - {name: a, shape: sphere, size: [0.02], mass: 1, friction: 0.5, colour: red}\n",
            r"field 'colour': unknown field",
        ),
        (
            "  - {name: 'a b', shape: sphere, size: [0.02], mass: 1, friction: 0.5}\n",
            r"field 'name': must use only letters",
        ),
        (
            "  - {name: a, shape: sphere, size: [0.02], mass: 1, friction: 0.5}\n"
            "  - {name: a, shape: sphere, size: [0.02], mass: 1, friction: 0.5}\n",
            r"object 'a': field 'name': duplicate name",
        ),
        (
            "  - {name: a, shape: mesh, mesh: nothere.obj, mass: 1, friction: 0.5}\n",
            r"field 'mesh': file not found",
        ),
        (
            "  - {name: a, shape: box, size: [0.01, 0.01, 0.01], mesh: x.obj, mass: 1,"
            " friction: 1}\n",
            r"field 'mesh': only allowed with shape: mesh",
        ),
        (
            "  - {name: a, shape: compound, mass: 1, friction: 0.5}\n",
            r"field 'parts': is required for shape compound",
        ),
        (
            "  - {name: a, shape: compound, mass: 1, friction: 0.5,"
            " parts: [{shape: box, size: [0.01, 0.01, 0.01]}]}\n",
            r"field 'parts\[0\].pos': is required",
        ),
        (
            "  - {name: a, shape: sphere, size: [0.02], mass: 1, friction: 0.5,"
            " rgba: [1, 0, 0, 2]}\n",
            r"field 'rgba\[3\]': must be <= 1",
        ),
    ],
)
def test_validation_errors_name_object_and_field(tmp_path, body, match):
    path = tmp_path / "objs.yaml"
    path.write_text(_yaml(body))
    with pytest.raises(ObjectSpecError, match=match) as info:
        load_object_set(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    "text, match",
    [
        ("objects: [", "not valid YAML"),
        ("objects: []", "is empty"),
        ("things: []", "'objects:'"),
        ("objects: [{name: a}]\nextra: 1", "unknown top-level"),
    ],
)
def test_file_level_errors(text, match):
    with pytest.raises(ObjectSpecError, match=match):
        parse_object_set(text, source="x.yaml")


def test_unknown_set_name_is_a_clear_error():
    with pytest.raises(ObjectSpecError, match="unknown object set 'nope'.*train, easy, hard"):
        load_object_set("nope")


def test_mesh_path_relative_to_yaml_and_scale(tmp_path):
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=[0.02, 0.04, 0.06]).export(tmp_path / "meshes" / "b.obj")
    path = tmp_path / "set.yaml"
    path.write_text(
        _yaml(
            "  - {name: b, shape: mesh, mesh: meshes/b.obj, scale: [2, 1, 1],"
            " mass: 0.1, friction: 0.5}\n"
        )
    )
    obj = load_object_set(path).get("b")
    assert obj.mesh_path == tmp_path / "meshes" / "b.obj"
    np.testing.assert_allclose(obj.half_extents_m(), [0.02, 0.02, 0.03], atol=1e-9)


def test_compound_bounds_follow_rotated_parts():
    text = _yaml(
        "  - {name: c, shape: compound, mass: 0.1, friction: 0.5, parts: ["
        "{shape: capsule, size: [0.01, 0.03], pos: [0, 0, 0], quat: [0.7071068, 0, 0.7071068, 0]},"
        "{shape: box, size: [0.01, 0.01, 0.01], pos: [0, 0, 0.02]}]}\n"
    )
    obj = parse_object_set(text, "c.yaml").get("c")
    lo, hi = obj.bounds_m()
    np.testing.assert_allclose(lo, [-0.04, -0.01, -0.01], atol=1e-6)
    np.testing.assert_allclose(hi, [0.04, 0.01, 0.03], atol=1e-6)


def test_subset_keeps_the_order_and_names_the_source(test_objects):
    sub = test_objects.subset(["ball", "cup"])
    assert sub.names() == ["ball", "cup"] and "[ball,cup]" in sub.source
    assert sub.content_sha256 != test_objects.content_sha256
    with pytest.raises(KeyError, match="no object named 'teapot'"):
        test_objects.subset(["teapot"])
    with pytest.raises(ValueError, match="at least one"):
        test_objects.subset([])


def test_the_rulebook_objects_are_new_and_as_their_tool_writes_them():
    from regrasp.sim.catalog.rulebook import RULEBOOK, rulebook_yaml

    assert RULEBOOK.read_text() == rulebook_yaml()  # regenerated, not edited by hand
    new = load_object_set(str(RULEBOOK))
    built_in = {o.name for s in ("train", "easy", "hard") for o in load_object_set(s).objects}
    assert len(new.objects) == 11 and not {o.name for o in new.objects} & built_in
    boule = new.get("petanque_boule")
    assert boule.mass_kg == 0.725 and boule.size == (0.0375,)  # the FIPJP rule's middle
    aa = new.get("aa_cell")
    assert aa.shape == "compound"  # 50.5 mm long, 14.5 mm across: it lies


def test_the_catalog_writes_the_built_in_sets_byte_for_byte(tmp_path):
    from regrasp.sim.catalog.__main__ import main
    from regrasp.sim.catalog.sets import ASSETS

    assert main(["--assets", str(tmp_path / "sets"), "--rulebook", str(tmp_path / "rb.yaml")]) == 0
    written = sorted(p.relative_to(tmp_path / "sets") for p in (tmp_path / "sets").rglob("*.*"))
    assert {str(p) for p in written} >= {"train.yaml", "easy.yaml", "hard.yaml", "meshes/rock.obj"}
    for rel in written:  # what make objects writes is what the package ships
        assert (tmp_path / "sets" / rel).read_bytes() == (ASSETS / rel).read_bytes(), rel
