"""Seeded fuzzing of the two real-world file formats a user hands in: Feeling-of-Success files
(`import-fos`) and robot.yaml (`run-hw --dry-run`). Every generated input must end in exit 0
with a valid dataset (or a dry run's episodes), or in a one-line error with exit 2, each in
bounded time, the whole run under an 8 GiB address-space limit (``resource.setrlimit``)."""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import yaml

from fos_layout import write_fos_folder

SEED, CASES = 20261218, 36
SMALL = {"kinect_hw": (27, 48), "gelsight_hw": (24, 32)}
LIMIT_BYTES = 8 << 30
RUNNER = r"""
import contextlib, io, json, sys, time
from regrasp.cli.main import main
results = []
for argv, verify in json.loads(sys.stdin.read()):
    err = io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(argv)
        except SystemExit as exc:  # argparse
            rc = exc.code
        ok = None
        if rc == 0 and verify:
            ok = main(["dataset", "verify", verify])
    results.append({"argv": argv, "rc": rc, "err": err.getvalue(), "verified": ok,
                    "seconds": time.perf_counter() - t0})
print(json.dumps(results))
"""


def _values(rng: np.random.Generator):
    """Values a careless or hostile file holds in place of the right one."""
    pool = [
        0, 1, -1, 0.7, 1.9, 1e300, -1e300, float("nan"), float("inf"), "", "x" * 300,
        "../../etc/passwd", "a\nb", [], [1, 2, 3], {"k": 1}, None, True, 10**12, "5",
    ]  # fmt: skip
    return pool[int(rng.integers(len(pool)))]


def _mutate_fos(path: Path, rng: np.random.Generator) -> None:
    kind = int(rng.integers(8))
    if kind == 7:  # bytes flipped or the file cut short
        raw = bytearray(path.read_bytes())
        at = int(rng.integers(len(raw)))
        if rng.random() < 0.5:
            raw = raw[:at]
        else:
            raw[at : at + 64] = (
                rng.integers(0, 256, min(64, len(raw) - at)).astype(np.uint8).tobytes()
            )
        path.write_bytes(bytes(raw))
        return
    with h5py.File(path, "a") as f:
        g = f["data"][sorted(f["data"])[int(rng.integers(len(f["data"])))]]
        key = sorted(g)[int(rng.integers(len(g)))]
        if kind == 0:  # another declared shape or type
            shape = tuple(int(v) for v in rng.choice([0, 1, 3, 7, 24, 4000, 10**5], 3))
            dtype = rng.choice(["uint8", "float64", "int16"])
            del g[key]
            g.create_dataset(key, shape=shape, dtype=dtype, chunks=True)
        elif kind == 1:  # a label or name of another value or type
            attr = "is_gripping" if rng.random() < 0.5 else "object_name"
            value = _values(rng)
            try:
                g.attrs[attr] = np.asarray(value) if not isinstance(value, dict) else str(value)
            except (TypeError, ValueError):
                g.attrs[attr] = np.bytes_(str(value).encode())
        elif kind == 2:
            del g[key]
        elif kind == 3:
            del g[key]
            g[key] = h5py.SoftLink("/data/nowhere" if rng.random() < 0.5 else "/data")
        elif kind == 4:
            del g[key]
            g[key] = h5py.ExternalLink("/etc/hostname", "/")
        elif kind == 5:  # a record that is a dataset
            name = g.name
            del f[name]
            f.create_dataset(name, data=np.arange(5))
        else:
            shape = (int(rng.integers(1, 10**6)),)
            del g.attrs["is_gripping"]
            g.create_dataset("is_gripping", shape=shape, dtype="float64", chunks=True)


def _mutate_robot(data: dict, rng: np.random.Generator) -> dict:
    paths = [
        ("gripper", "speed_mm_s"), ("gripper", "timeout_s"), ("gripper", "host"),
        ("gripper", "port"), ("gripper", "open_width_mm"), ("camera", "depth_scale_m"),
        ("camera", "intrinsics"), ("camera", "camera_to_table"), ("gelsight_left", "crop_px"),
        ("arm", "start_pose"), ("arm", "adapter"), ("arm", "options"), (None, "threshold"),
        (None, "max_regrasps"), (None, "episodes"), (None, "object_name"), (None, "workspace"),
        (None, "recipe"), (None, "seed"), (None, "no_such_key"),
    ]  # fmt: skip
    for _ in range(int(rng.integers(1, 3))):
        section, key = paths[int(rng.integers(len(paths)))]
        node = data if section is None else data.setdefault(section, {})
        if rng.random() < 0.15:
            node.pop(key, None)
        else:
            node[key] = _values(rng)
    return data


def test_fuzzed_inputs_end_in_a_dataset_or_one_line(tmp_path, tiny_model):
    import sys as _sys

    _sys.path.insert(0, str(Path(__file__).parents[1] / "hw"))
    from test_run_hw import _hardware_yaml

    rng = np.random.default_rng(SEED)
    jobs = []
    for i in range(CASES):
        src = tmp_path / f"fos{i}"
        write_fos_folder(src, ["mug", "duck"], per_object=1, files=1, seed=i, **SMALL)
        _mutate_fos(src / "calandra_corl2017_000.h5", rng)
        out = tmp_path / f"fos_out{i}"
        jobs.append((["import-fos", str(src), "--out", str(out), "--no-progress"], str(out)))
    for i in range(CASES):
        root = tmp_path / f"hw{i}"
        root.mkdir()
        config = _hardware_yaml(root, tiny_model)
        data = _mutate_robot(yaml.safe_load(open(config)), rng)
        Path(config).write_text(yaml.safe_dump(data))
        argv = ["run-hw", config, "--out", str(root / "run"), "--dry-run", "--episodes", "1"]
        jobs.append((argv, None))

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (LIMIT_BYTES, LIMIT_BYTES))

    done = subprocess.run(
        [sys.executable, "-c", RUNNER],
        input=json.dumps(jobs),
        preexec_fn=limit,
        capture_output=True,
        text=True,
        timeout=540,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    bad = [
        r
        for r in results
        if r["rc"] not in (0, 2)
        or (r["rc"] == 2 and r["err"].count("\n") != 1)
        or (r["rc"] == 0 and r["verified"] not in (None, 0))
        or r["seconds"] > 60
    ]
    assert bad == [], json.dumps(bad[:3], indent=1)[:3000]
    rcs = [r["rc"] for r in results]
    assert 0 in rcs and 2 in rcs  # the generator makes both kinds
