"""Checkpoints and object files a careless or hostile user might hand in: checked at load,
each problem one line with exit 2 naming the file (and the ensemble member, the tensor, the
object and the field)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import torch

from regrasp.cli.main import main
from regrasp.model.checkpoint import CHECKPOINT_FILE, CheckpointError, load_checkpoint


def _ensemble(tmp_path, tiny_model):
    """A two-member ensemble checkpoint made of the tiny model twice (save_ensemble)."""
    from regrasp.model.checkpoint import save_ensemble

    members = []
    for i in range(2):
        d = tmp_path / f"member{i}"
        d.mkdir()
        shutil.copy(tiny_model / CHECKPOINT_FILE, d / CHECKPOINT_FILE)
        members.append(d / CHECKPOINT_FILE)
    path = tmp_path / "ens" / CHECKPOINT_FILE
    path.parent.mkdir()
    save_ensemble(path, members)
    return path


def _rewrite(path, edit) -> None:
    raw = torch.load(path, weights_only=True)
    edit(raw)
    torch.save(raw, path)


def _record_fails(tmp_path, capsys, checkpoint, says) -> None:
    out = tmp_path / "out.gif"
    args = ["record", "--policy", "learned", "--checkpoint", str(checkpoint), "--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1, err
    assert not out.exists()


@pytest.mark.parametrize(
    "damage, says",
    [
        ("nan_member", "member 1: tensor"),
        ("cut_tensor", "member 0: tensor"),
        ("missing_key", "member 1: tensors missing or added"),
        ("cut_tensor_unchecked", "member 0 do not fit the model"),
        ("missing_key_unchecked", "member 1 do not fit the model"),
    ],
)
def test_a_broken_ensemble_member_is_named(tmp_path, tiny_model, capsys, damage, says):
    path = _ensemble(tmp_path, tiny_model)

    def edit(raw):
        first = next(iter(raw["members"][0]))
        weight = next(k for k, t in raw["members"][1].items() if t.is_floating_point())
        if damage == "nan_member":
            for t in raw["members"][1].values():
                if t.is_floating_point():
                    t.fill_(float("nan"))
        elif damage.startswith("cut_tensor"):
            raw["members"][0][first] = raw["members"][0][first].flatten()[:1].clone()
        else:
            del raw["members"][1][weight]
        if damage.endswith("unchecked"):  # as a checkpoint from before the checksums
            del raw["tensor_sha256"]

    _rewrite(path, edit)
    _record_fails(tmp_path, capsys, path.parent, says)


def test_overwritten_bytes_in_a_checkpoint_are_found(tmp_path, tiny_model, capsys):
    """Bytes flipped inside a tensor's storage unpickle as another valid number: the
    per-tensor checksum names the tensor."""
    path = tmp_path / CHECKPOINT_FILE
    shutil.copy(tiny_model / CHECKPOINT_FILE, path)
    _rewrite(path, lambda raw: raw["model"][next(iter(raw["model"]))].view(-1)[:1].add_(1.0))
    with pytest.raises(CheckpointError, match="fails its checksum"):
        load_checkpoint(path)
    _record_fails(tmp_path, capsys, path, "fails its checksum (the file was altered)")


def test_damaged_metadata_is_one_line(tmp_path, tiny_model, capsys):
    path = tmp_path / CHECKPOINT_FILE
    shutil.copy(tiny_model / CHECKPOINT_FILE, path)
    _rewrite(path, lambda raw: raw.update(model_config="{not json"))
    _record_fails(tmp_path, capsys, path, "its metadata is damaged")


OBJECT = "objects:\n  - {name: %s, shape: %s, %s mass: %s, friction: 0.5}\n"


@pytest.mark.parametrize(
    "name, shape, fields, mass, says",
    [
        ("ok", "compound", "parts: [{shape: box, size: [100, 0.01, 0.01], pos: [0, 0, 0]}],",
         "0.1", "parts[0].size[0]': must be <= 0.5"),
        ("ok", "compound", "parts: [{shape: box, size: [0.01, 0.01, 0.01], pos: [1000, 0, 0]}],",
         "0.1", "parts[0].pos[0]': must be <= 0.5"),
        ("ok", "compound",
         "parts: [{shape: box, size: [0.4, 0.01, 0.01], pos: [0.4, 0, 0]},"
         " {shape: box, size: [0.4, 0.01, 0.01], pos: [-0.4, 0, 0]}],",
         "0.1", "the object's half-extent 0.8 m exceeds 0.5 m"),
        ("ok", "box", "size: [0.01, 0.01, 0.01], com: [0, 0, 1000],", "0.1",
         "'com[2]': must be <= 0.5"),
        ("ok", "box", "size: [0.01, 0.01, 0.01],", "1.0e-300", "'mass': must be >= 0.001"),
        ("ok", "mesh", "mesh: cube.obj, scale: 1000000,", "0.1", "exceeds 0.5 m"),
        ("ok", "mesh", "mesh: nan.obj,", "0.1", "a vertex is not a finite number"),
        ('"a/b"', "box", "size: [0.01, 0.01, 0.01],", "0.1", "must use only letters"),
        ('"a\\n"', "box", "size: [0.01, 0.01, 0.01],", "0.1", "must use only letters"),
        ("7", "box", "size: [0.01, 0.01, 0.01],", "0.1", "must use only letters"),
    ],
)  # fmt: skip
def test_object_files_with_absurd_values_are_refused(tmp_path, capsys, name, shape, fields,
                                                     mass, says):  # fmt: skip
    cube = "".join(f"v {x} {y} {z}\n" for x in (0, 0.02) for y in (0, 0.02) for z in (0, 0.02))
    (tmp_path / "cube.obj").write_text(cube + "f 1 2 3\nf 5 6 7\n")
    (tmp_path / "nan.obj").write_text(cube.replace("v 0 0 0", "v nan 0 0") + "f 1 2 3\n")
    path = tmp_path / "objs.yaml"
    path.write_text(OBJECT % (name, shape, fields, mass))
    assert main(["objects", "list", str(path)]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1, err


def test_collect_refuses_a_nan_mesh_before_writing(tmp_path, capsys):
    cube = "".join(f"v {x} {y} {z}\n" for x in (0, 0.02) for y in (0, 0.02) for z in (0, 0.02))
    (tmp_path / "nan.obj").write_text(cube.replace("v 0 0 0", "v nan 0 0") + "f 1 2 3\n")
    path = tmp_path / "objs.yaml"
    path.write_text(OBJECT % ("ok", "mesh", "mesh: nan.obj,", "0.1"))
    out = tmp_path / "data"
    assert main(["collect", "--objects", str(path), "--trials", "1", "--out", str(out)]) == 2
    assert "a vertex is not a finite number" in capsys.readouterr().err
    assert not out.exists()  # no collection.json left behind


def test_the_built_in_sets_still_pass():
    from regrasp.sim.objects import load_object_set

    assert [len(load_object_set(s)) for s in ("train", "easy", "hard")] == [66, 11, 11]
    assert np.isfinite(load_object_set("hard").get("marker").half_extents_m()).all()
