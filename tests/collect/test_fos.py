"""`regrasp import-fos`: the Feeling-of-Success layout read, converted, resumed, refused."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from fos_layout import GELSIGHT_HW, KINECT_HW, write_fos_file, write_fos_folder
from regrasp import fields as F
from regrasp.cli.main import main
from regrasp.collect.fos import import_fos, scan_sources
from regrasp.data.dataset import GraspDataset
from regrasp.data.shards import DatasetError, list_shards
from regrasp.images import fit_image
from regrasp.sim.config import SimConfig

FIXTURE = Path(__file__).parents[1] / "fixtures" / "fos" / "flammkuchen_2grasps.h5"
SIM = SimConfig()
RGB_HW = (SIM.camera.rgb_height_px, SIM.camera.rgb_width_px)
TACTILE_HW = (SIM.gelsight_left.height_px, SIM.gelsight_left.width_px)


def _import(src, out, shard_trials=64, bgr=False):
    cfg = scan_sources(src, RGB_HW, TACTILE_HW, bgr, shard_trials)
    return import_fos(src, out, cfg, progress=False)


def _rows(out: Path) -> dict[str, np.ndarray]:
    rows: dict[str, list] = {}
    for shard in list_shards(out):
        with h5py.File(shard) as f:
            for name in f:
                rows.setdefault(name, []).extend(f[name][:])
    return {k: np.asarray(v) for k, v in rows.items()}


def _attr_kinds(obj) -> dict[str, str]:
    return {k: np.asarray(v).dtype.kind for k, v in obj.attrs.items() if k != "TITLE"}


def test_the_synthetic_layout_is_the_one_flammkuchen_writes(tmp_path):
    ours = write_fos_file(
        tmp_path / "x.h5", [{**{k: v for k, v in _fixture_record(0).items()}}, _fixture_record(1)]
    )
    with h5py.File(FIXTURE) as real, h5py.File(ours) as mine:
        assert _attr_kinds(mine) == _attr_kinds(real)
        for path in ("data", "data/i0", "data/i1"):
            assert _attr_kinds(mine[path]) == _attr_kinds(real[path]), path
            assert mine[path].attrs["TITLE"] == real[path].attrs["TITLE"], path
        assert sorted(mine["data/i0"]) == sorted(real["data/i0"])
        for key in real["data/i0"]:
            a, b = real["data/i0"][key], mine["data/i0"][key]
            assert (a.dtype, a.compression, a.shuffle) == (b.dtype, b.compression, b.shuffle)
            assert dict(a.attrs).keys() - {"TITLE"} == dict(b.attrs).keys()


def _fixture_record(i: int) -> dict:
    with h5py.File(FIXTURE) as f:
        g = f[f"data/i{i}"]
        rec = {k: g[k][()] for k in g}
        rec["object_name"] = g.attrs["object_name"].decode()
        rec["is_gripping"] = bool(g.attrs["is_gripping"])
        return rec


def test_a_file_flammkuchen_wrote_imports(tmp_path):
    assert _import(FIXTURE, tmp_path / "out") == 2
    rows = _rows(tmp_path / "out")
    assert rows[F.OBJECT_NAME].astype(str).tolist() == [
        "yellow_mug",
        "rubber_duck",
    ]  # a space becomes _, as object files spell names
    assert rows[F.LABEL_SIM].tolist() == [1, 0]
    # the duck was dropped: no contact on the gels after the lift; the mug still pressed them
    assert rows[F.LABEL_TACTILE].tolist() == [1, 0]
    assert set(rows[F.KIND].astype(str)) == {"evaluate"}
    assert np.isnan(rows[F.POSE]).all() and np.isnan(rows[F.FORCE_BEFORE]).all()
    assert not rows[F.ACTION].any() and rows[F.GEL].tolist() == [-1, -1]
    for i in range(2):
        rec = _fixture_record(i)
        assert np.array_equal(rows[F.RGB][i], fit_image(rec["kinectA_rgb_during"], *RGB_HW))
        assert np.array_equal(
            rows[F.TACTILE["right"]][i], fit_image(rec["gelsightB_during"], *TACTILE_HW)
        )
        assert np.array_equal(
            rows[F.TACTILE_BACKGROUND["left"]][i], fit_image(rec["gelsightA_before"], *TACTILE_HW)
        )


def test_documented_sizes_round_trip_across_files(tmp_path):
    records = write_fos_folder(tmp_path / "src", ["mug", "duck", "can"], per_object=2)
    assert records[0]["kinectA_rgb_during"].shape[:2] == KINECT_HW
    assert records[0]["gelsightA_during"].shape[:2] == GELSIGHT_HW
    assert _import(tmp_path / "src", tmp_path / "out", shard_trials=4) == 6
    assert [p.name for p in list_shards(tmp_path / "out")] == [
        "shard-0000000-0004.h5",
        "shard-0000004-0002.h5",
    ]
    rows = _rows(tmp_path / "out")
    assert rows[F.TRIAL_ID].tolist() == list(range(6))
    assert rows[F.OBJECT_NAME].astype(str).tolist() == [r["object_name"].decode() for r in records]
    assert rows[F.LABEL_SIM].tolist() == [int(r["is_gripping"]) for r in records]
    assert rows[F.LABEL_TACTILE].tolist() == rows[F.LABEL_SIM].tolist()
    for i, rec in enumerate(records):
        assert np.array_equal(
            rows[F.TACTILE["left"]][i], fit_image(rec["gelsightA_during"], *TACTILE_HW)
        )
        assert np.array_equal(rows[F.RGB][i], fit_image(rec["kinectA_rgb_during"], *RGB_HW))
    ds = GraspDataset(tmp_path / "out")
    assert len(ds) == 6 and not ds.has_actions()
    assert ds[0][F.RGB].shape == (*RGB_HW, 3)


def test_bgr_files_are_turned_to_rgb(tmp_path):
    _import(FIXTURE, tmp_path / "rgb")
    _import(FIXTURE, tmp_path / "bgr", bgr=True)
    a, b = _rows(tmp_path / "rgb")[F.RGB], _rows(tmp_path / "bgr")[F.RGB]
    assert np.array_equal(a, b[..., ::-1]) and not np.array_equal(a, b)


def test_resume_keeps_finished_shards_and_redoes_broken_ones(tmp_path):
    write_fos_folder(
        tmp_path / "src", ["mug", "duck"], per_object=3, kinect_hw=(54, 96), gelsight_hw=(48, 64)
    )
    _import(tmp_path / "src", tmp_path / "fresh", shard_trials=2)
    _import(tmp_path / "src", tmp_path / "out", shard_trials=2)
    shards = list_shards(tmp_path / "out")
    shards[0].unlink()
    raw = bytearray(shards[1].read_bytes())
    at = len(raw) // 2
    raw[at : at + 8] = bytes(8)  # inside the image chunks
    shards[1].write_bytes(bytes(raw))
    assert _import(tmp_path / "src", tmp_path / "out", shard_trials=2) == 4
    for a, b in zip(list_shards(tmp_path / "fresh"), list_shards(tmp_path / "out"), strict=True):
        assert a.read_bytes() == b.read_bytes()
    assert (tmp_path / "out" / (shards[1].name + ".broken")).exists()
    # another source (a grasp added) or other options: refused, nothing changed
    write_fos_folder(
        tmp_path / "src",
        ["mug", "duck", "can"],
        per_object=3,
        kinect_hw=(54, 96),
        gelsight_hw=(48, 64),
    )
    with pytest.raises(DatasetError, match="changed since this import began"):
        _import(tmp_path / "src", tmp_path / "out", shard_trials=2)


@pytest.mark.parametrize(
    "damage, message",
    [
        ("pickled", "stored pickled"),
        ("no_label", "no is_gripping"),
        ("float_image", "expected an H x W x 3 uint8 image"),
        ("gray_image", "expected an H x W x 3 uint8 image"),
        ("label_2", "must be exactly 0 or 1"),
    ],
)
def test_bad_records_are_named(tmp_path, damage, message):
    rec = _fixture_record(0)
    if damage == "no_label":
        del rec["is_gripping"]
    elif damage == "float_image":
        rec["gelsightA_during"] = rec["gelsightA_during"].astype(np.float32)
    elif damage == "gray_image":
        rec["gelsightB_before"] = rec["gelsightB_before"][..., 0]
    path = write_fos_file(tmp_path / "bad.h5", [_fixture_record(1), rec])
    with h5py.File(path, "a") as f:
        if damage == "pickled":
            del f["data"]
            f.create_dataset("data", data=np.frombuffer(b"\x80\x04pickle", np.uint8))
        if damage == "label_2":
            f["data/i1"].attrs["is_gripping"] = np.uint8(2)
    with pytest.raises(DatasetError, match=message) as err:
        _import(path, tmp_path / "out")
    if damage != "pickled":
        assert "/data/i1" in str(err.value)


def test_cli_refuses_what_is_not_the_dataset(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    (tmp_path / "text.h5").write_text("not hdf5")
    assert main(["import-fos", str(tmp_path / "empty"), "--out", str(tmp_path / "o1")]) == 2
    assert "no .h5 files" in capsys.readouterr().err
    assert main(["import-fos", str(tmp_path / "text.h5"), "--out", str(tmp_path / "o2")]) == 2
    assert "not a readable HDF5 file" in capsys.readouterr().err
    assert not (tmp_path / "o1").exists() and not (tmp_path / "o2").exists()


@pytest.fixture(scope="module")
def real_folder(tmp_path_factory):
    """Twelve imported grasps of four objects, small images."""
    root = tmp_path_factory.mktemp("fos")
    write_fos_folder(
        root / "src",
        ["mug", "duck", "can", "box"],
        per_object=3,
        kinect_hw=(54, 96),
        gelsight_hw=(48, 64),
    )
    assert (
        main(["import-fos", str(root / "src"), "--out", str(root / "real"), "--no-progress"]) == 0
    )
    return root / "real"


def test_info_train_and_crossval_on_real_grasps(real_folder, tmp_path, capsys):
    assert main(["dataset", "info", str(real_folder)]) == 0
    assert "evaluate 12" in capsys.readouterr().out
    args = ["--preset", "tiny", "--iterations", "3", "--no-progress"]
    assert (
        main(
            [
                "train",
                str(real_folder),
                "--variant",
                "tactile_vision",
                "--out",
                str(tmp_path / "t"),
                *args,
            ]
        )
        == 2
    )
    assert "lack (imported real grasps); train a no-action variant" in capsys.readouterr().err
    assert (
        main(
            [
                "train",
                str(real_folder),
                "--variant",
                "tactile_no_action",
                "--out",
                str(tmp_path / "t"),
                *args,
            ]
        )
        == 0
    )
    assert (
        main(["crossval", str(real_folder), "--folds", "2", "--out", str(tmp_path / "cv"), *args])
        == 0
    )
    table = (tmp_path / "cv" / "table1.md").read_text()
    for row in ("Vision (no action)", "Tactile (no action)", "Tactile + Vision (no action)"):
        assert f"| {row} |" in table
    assert "80.28" not in table  # the 2018 paper's rows predict future grasps: not beside
    result = json.loads((tmp_path / "cv" / "crossval.json").read_text())
    assert [r["model"] for r in result["rows"]][0] == "chance" and result["paper"] == {}


def test_evaluate_transfer_scores_real_grasps(
    real_folder, small_dataset, tiny_model, tmp_path, capsys
):
    model = tmp_path / "sim_model"
    assert (
        main(
            [
                "train",
                str(small_dataset),
                "--variant",
                "tactile_vision_no_action",
                "--preset",
                "tiny",
                "--iterations",
                "3",
                "--out",
                str(model),
                "--no-progress",
            ]
        )
        == 0
    )
    out = tmp_path / "transfer"
    assert (
        main(
            [
                "evaluate-transfer",
                "--checkpoint",
                str(model),
                "--data",
                str(real_folder),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    r = json.loads((out / "transfer.json").read_text())
    assert r["grasps"] == 12 and r["objects"] == 4 and r["success_rate"] == 0.5
    assert sum(o["n"] for o in r["per_object"].values()) == 12
    lo, hi = r["accuracy"]["ci95"]
    assert lo <= r["accuracy"]["rate"] <= hi and (out / "reliability.png").is_file()
    assert "| mug | 3 |" in (out / "transfer.md").read_text()
    capsys.readouterr()
    assert (
        main(
            [
                "evaluate-transfer",
                "--checkpoint",
                str(tiny_model),
                "--data",
                str(real_folder),
                "--out",
                str(tmp_path / "t2"),
            ]
        )
        == 2
    )
    assert "needs an action and a pose" in capsys.readouterr().err
