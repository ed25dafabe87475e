"""`regrasp import-fos` against hostile files: declared sizes checked before reading, no
data read from outside the source, one-line errors with exit 2 instead of tracebacks, labels
and names exactly as documented, and a source changed under a resumed import refused."""

from __future__ import annotations

import resource
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from fos_layout import write_fos_file, write_fos_folder
from regrasp.cli.main import main

SMALL = {"kinect_hw": (27, 48), "gelsight_hw": (24, 32)}


def _one_file(tmp_path: Path) -> Path:
    write_fos_folder(tmp_path / "src", ["mug", "duck"], per_object=1, files=1, **SMALL)
    return tmp_path / "src" / "calandra_corl2017_000.h5"


def _refused(tmp_path: Path, capsys, src: Path, says: str) -> None:
    out = tmp_path / "out"
    t0 = time.perf_counter()
    assert main(["import-fos", str(src), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1, err  # one line
    assert time.perf_counter() - t0 < 30
    assert not out.exists() or not list(out.glob("shard-*.h5"))


def test_a_small_file_declaring_a_huge_image_is_refused_before_reading(tmp_path, capsys):
    """100000 x 100000 x 3 declared in a file of a few kilobytes: 27.9 GiB if read."""
    path = _one_file(tmp_path)
    with h5py.File(path, "a") as f:
        del f["data/i0/gelsightA_during"]
        f["data/i0"].create_dataset(
            "gelsightA_during", shape=(100000, 100000, 3), dtype=np.uint8, chunks=(64, 64, 3),
            compression="gzip",
        )  # fmt: skip
    assert path.stat().st_size < 1 << 20
    _refused(tmp_path, capsys, path, "expected an H x W x 3 uint8 image of at most 1080 x 1920")


def test_a_huge_declared_label_array_is_refused_before_reading(tmp_path, capsys):
    path = _one_file(tmp_path)
    with h5py.File(path, "a") as f:
        del f["data/i0"].attrs["is_gripping"]
        f["data/i0"].create_dataset(
            "is_gripping", shape=(10**9,), dtype=np.float64, chunks=(1 << 16,), compression="gzip"
        )
    _refused(tmp_path, capsys, path, "is_gripping must be one value")


def test_the_import_runs_in_bounded_memory(tmp_path):
    """The same huge declarations under an 8 GiB address-space limit end in exit 2 (they
    asked for 27.9 GiB and 9.3 GiB when they were read)."""
    path = _one_file(tmp_path)
    with h5py.File(path, "a") as f:
        del f["data/i0/gelsightA_during"]
        f["data/i0"].create_dataset(
            "gelsightA_during", shape=(100000, 100000, 3), dtype=np.uint8, chunks=(64, 64, 3)
        )

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (8 << 30, 8 << 30))

    code = (
        "import sys; from regrasp.cli.main import main; "
        f"sys.exit(main(['import-fos', {str(path)!r}, '--out', {str(tmp_path / 'o')!r}]))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], preexec_fn=limit, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2, done.stderr[-1000:]
    assert "at most 1080 x 1920" in done.stderr


@pytest.mark.parametrize("how", ["external_link_record", "external_link_data", "external_storage"])
def test_nothing_is_read_from_outside_the_source(tmp_path, capsys, how):
    path = _one_file(tmp_path)
    other = tmp_path / "other.h5"
    write_fos_file(other, [])  # any file: its bytes must not become this dataset's
    secret = tmp_path / "secret.bin"
    secret.write_bytes(bytes(range(256)) * 40)
    with h5py.File(path, "a") as f:
        if how == "external_link_record":
            del f["data/i1"]
            f["data/i1"] = h5py.ExternalLink(str(other), "/data")
        elif how == "external_link_data":
            del f["data"]
            f["data"] = h5py.ExternalLink(str(other), "/data")
        else:
            del f["data/i0/gelsightA_before"]
            f["data/i0"].create_dataset(
                "gelsightA_before", shape=(24, 32, 3), dtype=np.uint8,
                external=[(str(secret), 0, 24 * 32 * 3)],
            )  # fmt: skip
    says = "only data stored in the file is read"
    _refused(tmp_path, capsys, path, says)


@pytest.mark.parametrize(
    "damage, says",
    [
        ("dangling_link", "is a soft link"),
        ("record_as_dataset", "is a dataset, expected a grasp's group"),
        ("infinite_label", "must be exactly 0 or 1"),
        ("label_0_7", "must be exactly 0 or 1, got 0.7"),
        ("label_1_9", "must be exactly 0 or 1, got 1.9"),
        ("name_with_slash", "must use only letters, digits, _ and -"),
        ("name_with_newline", "must use only letters, digits, _ and -"),
        ("name_not_text", "object_name must be text"),
        ("corrupt_header", "HDF5"),
    ],
)
def test_broken_or_wrong_records_are_one_line(tmp_path, capsys, damage, says):
    path = _one_file(tmp_path)
    with h5py.File(path, "a") as f:
        g = f["data/i1"]
        if damage == "dangling_link":
            del f["data/i1"]
            f["data/i1"] = h5py.SoftLink("/nowhere")
        elif damage == "record_as_dataset":
            del f["data/i1"]
            f["data"].create_dataset("i1", data=np.zeros(3))
        elif damage.startswith("label") or damage == "infinite_label":
            value = {"infinite_label": np.inf, "label_0_7": 0.7, "label_1_9": 1.9}[damage]
            g.attrs["is_gripping"] = np.float64(value)
        elif damage == "name_with_slash":
            g.attrs["object_name"] = np.bytes_(b"../../etc")
        elif damage == "name_with_newline":
            g.attrs["object_name"] = np.bytes_(b"mug\n")
        elif damage == "name_not_text":
            g.attrs["object_name"] = np.int64(7)
    if damage == "corrupt_header":
        raw = bytearray(path.read_bytes())
        raw[64:1024] = bytes(range(256)) * 3 + bytes(192)
        path.write_bytes(bytes(raw))
    _refused(tmp_path, capsys, path, says)


def test_a_source_changed_in_place_is_refused_on_resume(tmp_path, capsys):
    """Same name, same size, same grasp count, other labels: a resumed import would mix
    the two; the content hash in collection.json names the file."""
    write_fos_folder(tmp_path / "src", ["mug", "duck"], per_object=2, files=2, **SMALL)
    out = tmp_path / "out"
    args = ["import-fos", str(tmp_path / "src"), "--out", str(out), "--shard-trials", "2"]
    assert main([*args, "--no-progress"]) == 0
    capsys.readouterr()
    first = sorted(out.glob("shard-*.h5"))
    first[-1].unlink()  # an interrupted import: the last shard is missing
    src = tmp_path / "src" / "calandra_corl2017_001.h5"
    size = src.stat().st_size
    with h5py.File(src, "a") as f:
        f["data/i0"].attrs["is_gripping"] = np.uint8(1 - int(f["data/i0"].attrs["is_gripping"]))
    assert src.stat().st_size == size
    assert main([*args, "--no-progress"]) == 2
    assert "source calandra_corl2017_001.h5 changed since this import began" in (
        capsys.readouterr().err
    )


def test_a_failed_first_import_does_not_block_the_corrected_rerun(tmp_path, capsys):
    """A record whose pixels cannot be decoded fails the first import before its first
    shard; after the file is fixed, the same command imports it."""
    path = _one_file(tmp_path)
    out = tmp_path / "out"
    args = ["import-fos", str(path), "--out", str(out), "--no-progress"]
    # the first run fails while converting: a chunk whose checksum is wrong (the scan reads
    # no pixels, so collection.json is written first)
    with h5py.File(path, "a") as f:
        img = f["data/i0/gelsightA_during"][()]
        del f["data/i0/gelsightA_during"]
        f["data/i0"].create_dataset("gelsightA_during", data=img, chunks=img.shape,
                                    fletcher32=True)  # fmt: skip
        loc = f["data/i0/gelsightA_during"].id.get_chunk_info(0).byte_offset
    raw = bytearray(path.read_bytes())
    raw[loc : loc + 16] = bytes(b ^ 0xFF for b in raw[loc : loc + 16])
    path.write_bytes(bytes(raw))
    assert main(args) == 2
    assert "unreadable" in capsys.readouterr().err
    assert not list(out.glob("shard-*.h5"))
    write_fos_folder(tmp_path / "src", ["mug", "duck"], per_object=1, files=1, **SMALL)  # fixed
    assert main(args) == 0
    assert len(list(out.glob("shard-*.h5"))) == 1
