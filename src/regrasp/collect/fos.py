"""Import the public Feeling-of-Success dataset (Calandra et al., CoRL 2017) as a dataset
folder: real grasps, two GelSights and a Kinect 2, each judged as it is (no action).

The release is a folder of ``calandra_corl2017_XXX.h5`` files, each written by deepdish (or
its fork flammkuchen) from a Python list of per-grasp dicts. deepdish stores such a list of
fewer than 256 entries as the group ``/data`` (title ``list:N``) with one group per grasp,
``/data/i0`` ... ``/data/i{N-1}``; in each, the images are datasets (zlib-compressed HDF5,
readable by h5py) and the scalars ``object_name`` (bytes) and ``is_gripping`` (bool) are
attributes. This reader takes scalars from the attributes or, if re-saved, from datasets.

Each grasp becomes one example of kind ``evaluate``: the state is the grasp *during* (the
fingers closed, before the lift) -- front RGB ``kinectA_rgb_during``, GelSights A (left) and
B (right) ``gelsight?_during`` with ``gelsight?_before`` as their pre-contact frames -- and
the label ``label_sim`` is the dataset's ``is_gripping``. ``label_tactile`` is this project's
contact detector on the ``_after`` frames (``collect.labels``), so ``dataset info`` reports
how it agrees with the authors' labels. The action is empty (zeros), the pose and the forces
unknown (NaN), seed and gel -1. Images are cropped to the simulator's aspect ratios about
their centre and resized to its sensor sizes. The data are CC BY-NC-ND: convert locally,
never redistribute the converted folder.
"""

from __future__ import annotations

import json
import unicodedata
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from regrasp import fields as F
from regrasp.collect.labels import tactile_contact
from regrasp.collect.workers import plan_chunks
from regrasp.data.schema import SCHEMA_VERSION, UNKNOWN
from regrasp.data.shards import DatasetError, prepare_dataset_folder, shard_name, write_shard
from regrasp.errors import ConfigError, RegraspError
from regrasp.images import fit_image, rgb_uint8

SOURCE = "feeling-of-success"
SOURCE_SUFFIXES = (".h5", ".hdf5")
OBJECT_NAME, IS_GRIPPING = F.OBJECT_NAME, "is_gripping"  # the record keys (ours is spelled alike)
STAGES = ("before", "during", "after")
RGB_KEY = "kinectA_rgb_{}"
GELSIGHT_KEY = {"left": "gelsightA_{}", "right": "gelsightB_{}"}  # A on the left finger
RECORD_KEYS = (
    OBJECT_NAME,
    IS_GRIPPING,
    *(RGB_KEY.format(s) for s in STAGES),
    *(k.format(s) for k in GELSIGHT_KEY.values() for s in STAGES),
)
NEEDED_IMAGES = (
    RGB_KEY.format("during"),
    *(k.format(s) for k in GELSIGHT_KEY.values() for s in STAGES),
)


@dataclass(frozen=True)
class ImportConfig:
    """What an import made of its sources; saved in collection.json, checked on resume."""

    sources: tuple[tuple[str, int, int], ...]  # (file name, bytes, grasps), in trial order
    rgb_size_px: tuple[int, int]  # height, width: the simulator's front camera
    tactile_size_px: tuple[int, int]  # the simulator's GelSight
    bgr: bool = False  # the files hold OpenCV's channel order
    shard_trials: int = 64

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def source_files(src: str | Path) -> list[Path]:
    """The dataset's files: ``src`` itself, or its ``*.h5``/``*.hdf5`` files, sorted."""
    src = Path(src)
    if src.is_file():
        return [src]
    if not src.is_dir():
        raise DatasetError(f"{src}: no such file or folder (the Feeling-of-Success .h5 files)")
    files = sorted(p for p in src.iterdir() if p.suffix in SOURCE_SUFFIXES and p.is_file())
    if not files:
        raise DatasetError(f"{src}: no .h5 files (the Feeling-of-Success calandra_corl2017_*.h5)")
    return files


def _open(path: Path) -> h5py.File:
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        raise DatasetError(f"{path}: not a readable HDF5 file ({exc})") from exc


def _record_names(f: h5py.File, path: Path) -> list[str]:
    """The grasp groups of a deepdish list, in list order."""
    data = f.get("data")
    if data is None:
        raise DatasetError(f"{path}: no /data (not a deepdish list of grasps)")
    if not isinstance(data, h5py.Group):
        raise DatasetError(
            f"{path}: /data is stored pickled (deepdish pickles lists of 256 or "
            "more entries); pickles are not read: re-save it in smaller lists"
        )
    names = list(data.keys())
    indexed = all(n[:1] == "i" and n[1:].isdigit() for n in names)
    return sorted(names, key=lambda n: int(n[1:])) if indexed else sorted(names)


def _scalar(group: h5py.Group, key: str, where: str) -> Any:
    if key in group.attrs:
        value = group.attrs[key]
    elif key in group:
        value = group[key][()]
    else:
        raise DatasetError(f"{where}: no {key}")
    value = np.asarray(value)
    return value.reshape(-1)[0] if value.size == 1 else value


def _object_name(group: h5py.Group, where: str) -> str:
    raw = _scalar(group, OBJECT_NAME, where)
    name = raw.decode("utf-8", "replace") if isinstance(raw, bytes) else str(raw)
    name = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode().strip()
    if not name:
        raise DatasetError(f"{where}: empty {OBJECT_NAME}")
    if len(name) > F.OBJECT_NAME_MAX_CHARS:
        raise DatasetError(
            f"{where}: {OBJECT_NAME} longer than {F.OBJECT_NAME_MAX_CHARS} characters: {name[:80]}"
        )
    return name


def _label(group: h5py.Group, where: str) -> int:
    value = _scalar(group, IS_GRIPPING, where)
    try:
        label = int(value)
    except (TypeError, ValueError) as exc:
        raise DatasetError(f"{where}: {IS_GRIPPING} is not a truth value ({value!r})") from exc
    if label not in (0, 1):
        raise DatasetError(f"{where}: {IS_GRIPPING} must be 0 or 1, got {label}")
    return label


def _image(group: h5py.Group, key: str, where: str, bgr: bool) -> np.ndarray:
    if key not in group:
        raise DatasetError(f"{where}: no {key}")
    try:
        raw = group[key][()]
    except OSError as exc:  # a corrupt chunk, or a filter (blosc) this HDF5 lacks
        raise DatasetError(f"{where}/{key}: unreadable ({exc})") from exc
    try:
        return rgb_uint8(raw, f"{where}/{key}", bgr)
    except RegraspError as exc:
        raise DatasetError(str(exc)) from exc


def fos_example(group: h5py.Group, where: str, trial_id: int, cfg: ImportConfig) -> dict:
    """One grasp record as an ``evaluate`` example (module docstring)."""
    rgb_h, rgb_w = cfg.rgb_size_px
    tac_h, tac_w = cfg.tactile_size_px
    ex: dict[str, Any] = {
        F.RGB: fit_image(_image(group, RGB_KEY.format("during"), where, cfg.bgr), rgb_h, rgb_w)
    }
    touching = []
    for side, key in GELSIGHT_KEY.items():
        before, during, after = (
            fit_image(_image(group, key.format(s), where, cfg.bgr), tac_h, tac_w) for s in STAGES
        )
        ex[F.TACTILE[side]], ex[F.TACTILE_BACKGROUND[side]] = during, before
        touching.append(tactile_contact(after, before))
    unknown = float("nan")
    ex.update(
        {
            F.POSE: np.full(4, unknown),
            F.ACTION: np.zeros(5),
            F.ACTION_GRIPPER_FRAME: np.zeros(3),
            F.FORCE_BEFORE: unknown,
            F.FORCE_AFTER: unknown,
            F.LABEL_SIM: _label(group, where),
            F.LABEL_TACTILE: int(all(touching)),
            F.TRIAL_ID: trial_id,
            F.SEED: UNKNOWN,
            F.GEL: UNKNOWN,
            F.KIND: "evaluate",
            F.OBJECT_NAME: _object_name(group, where),
        }
    )
    return ex


def scan_sources(
    src: str | Path,
    rgb_size_px: tuple[int, int],
    tactile_size_px: tuple[int, int],
    bgr: bool = False,
    shard_trials: int = 64,
) -> ImportConfig:
    """The import's config: every source file opened and its grasps counted (a file that is
    no deepdish list of grasps is refused here, before anything is written)."""
    if shard_trials < 1:
        raise ConfigError("shard_trials", f"must be at least 1, got {shard_trials}")
    sources = []
    for path in source_files(src):
        with _open(path) as f:
            n = len(_record_names(f, path))
        if n == 0:
            raise DatasetError(f"{path}: /data holds no grasps")
        sources.append((path.name, path.stat().st_size, n))
    return ImportConfig(
        tuple(sources), tuple(rgb_size_px), tuple(tactile_size_px), bgr, shard_trials
    )


def import_fos(src: str | Path, out: str | Path, cfg: ImportConfig, progress: bool = True) -> int:
    """Convert the grasps of ``src`` (``scan_sources``' files) into shards of ``out``,
    resuming: finished shards are kept (a broken one is made again). Returns the grasps this
    call converted."""
    from tqdm import tqdm

    src, out = Path(src), Path(out)
    folder = src if src.is_dir() else src.parent
    meta = {"schema_version": SCHEMA_VERSION, "source": SOURCE, "import_config": cfg.to_dict()}
    meta = json.loads(json.dumps(meta))  # tuples -> lists, as they read back
    done = prepare_dataset_folder(out, meta, ("schema_version", "source", "import_config"))
    owners = [(folder / name, k) for name, _, n in cfg.sources for k in range(n)]
    chunks = plan_chunks(done, len(owners), cfg.shard_trials)
    converted = 0
    with tqdm(
        total=sum(map(len, chunks)), unit="grasp", disable=not progress, desc="import-fos"
    ) as bar:
        for chunk in chunks:
            examples = _convert(chunk, owners, cfg, bar)
            write_shard(
                out / shard_name(chunk[0], len(chunk)),
                examples,
                {"source": SOURCE, "trial_ids": chunk},
            )
            converted += len(chunk)
    return converted


def _convert(
    chunk: list[int], owners: list[tuple[Path, int]], cfg: ImportConfig, bar
) -> list[dict]:
    """The examples of the grasps ``chunk`` (trial ids), each file opened once."""
    examples: list[dict] = []
    by_file: dict[Path, list[tuple[int, int]]] = {}
    for trial_id in chunk:
        path, k = owners[trial_id]
        by_file.setdefault(path, []).append((trial_id, k))
    for path, grasps in by_file.items():
        with _open(path) as f:
            names = _record_names(f, path)
            for trial_id, k in grasps:
                where = f"{path}:/data/{names[k]}"
                examples.append(fos_example(f["data"][names[k]], where, trial_id, cfg))
                bar.update(1)
    return examples
