"""Synthetic Feeling-of-Success files in the layout deepdish/flammkuchen write (checked
against a file flammkuchen 1.0.3 wrote: tests/fixtures/fos/flammkuchen_2grasps.h5).

Root attributes DEEPDISH_IO_VERSION 12 and PyTables' CLASS/VERSION; ``/data`` a group titled
``list:N``; ``/data/iK`` groups titled ``dict:11`` with ``object_name`` (bytes) and
``is_gripping`` (uint8, PyTables' bool) as attributes and the nine images as gzip + shuffle
compressed uint8 datasets. Image sizes default to what the authors' recorders took: the
Kinect 2's qhd colour stream (960 x 540, ``KinectA.py``: /kinect2/qhd/image_color) and 640 x
480 GelSight frames.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

KINECT_HW = (540, 960)
GELSIGHT_HW = (480, 640)
STAGES = ("before", "during", "after")


def fos_record(
    rng: np.random.Generator,
    name: str,
    gripping: bool,
    kinect_hw=KINECT_HW,
    gelsight_hw=GELSIGHT_HW,
) -> dict:
    """One grasp: smooth images (they compress), a bright contact patch on both gels during
    the grasp and, when it held, after the lift."""
    h, w = gelsight_hw
    yy, xx = np.mgrid[0:h, 0:w]
    rec = {"object_name": name.encode(), "is_gripping": gripping}
    for s in STAGES:
        kinect = np.zeros((*kinect_hw, 3), np.uint8)
        kinect[..., 0] = rng.integers(0, 255)
        kinect[kinect_hw[0] // 3 :, :, 1] = 90
        rec[f"kinectA_rgb_{s}"] = kinect
        for gel in "AB":
            img = np.stack([xx * 200 // w, yy * 200 // h, np.full_like(xx, 120)], -1)
            if s == "during" or (s == "after" and gripping):
                img[h // 3 : h // 2, w // 3 : w // 2] += 50
            rec[f"gelsight{gel}_{s}"] = img.astype(np.uint8)
    return rec


def write_fos_file(path: Path, records: list[dict]) -> Path:
    """``records`` (dicts of the dataset's keys) as deepdish writes a list of them."""
    with h5py.File(path, "w") as f:
        f.attrs.update(
            {
                "CLASS": np.bytes_(b"GROUP"),
                "VERSION": np.bytes_(b"1.0"),
                "PYTABLES_FORMAT_VERSION": np.bytes_(b"2.1"),
                "DEEPDISH_IO_VERSION": np.int64(12),
                "DEEPDISH_IO_DEEPDISH_IO_UNPACK": np.uint8(1),
            }
        )
        data = f.create_group("data")
        data.attrs.update(
            {
                "CLASS": np.bytes_(b"GROUP"),
                "VERSION": np.bytes_(b"1.0"),
                "TITLE": np.bytes_(f"list:{len(records)}".encode()),
            }
        )
        for i, rec in enumerate(records):
            g = data.create_group(f"i{i}")
            g.attrs.update(
                {
                    "CLASS": np.bytes_(b"GROUP"),
                    "VERSION": np.bytes_(b"1.0"),
                    "TITLE": np.bytes_(f"dict:{len(rec)}".encode()),
                }
            )
            for key, value in rec.items():
                if isinstance(value, np.ndarray):
                    d = g.create_dataset(
                        key, data=value, compression="gzip", compression_opts=9, shuffle=True
                    )
                    d.attrs.update({"CLASS": np.bytes_(b"CARRAY"), "VERSION": np.bytes_(b"1.1")})
                elif isinstance(value, bool):
                    g.attrs[key] = np.uint8(value)
                else:
                    g.attrs[key] = np.bytes_(value)
    return path


def write_fos_folder(
    folder: Path, objects: list[str], per_object: int, files: int = 2, seed: int = 0, **sizes
) -> list[dict]:
    """``per_object`` grasps of each object, alternately held and dropped, spread over
    ``files`` files calandra_corl2017_000.h5, ...; returns the records in trial order."""
    rng = np.random.default_rng(seed)
    records = [
        fos_record(rng, name, (k + j) % 2 == 0, **sizes)
        for k, name in enumerate(objects)
        for j in range(per_object)
    ]
    folder.mkdir(parents=True, exist_ok=True)
    step = -(-len(records) // files)
    for i in range(files):
        write_fos_file(folder / f"calandra_corl2017_{i:03d}.h5", records[i * step : (i + 1) * step])
    return records
