"""Model benchmark: training examples/s per preset and precision, inference ms per example, and
`regrasp train` end to end, on this machine's CPU (or a GPU when there is one).

    .venv/bin/python benchmarks/bench_model.py [--json] [--presets tiny cpu paper]
        [--data DIR] [--train-iterations N]

Model alone: synthetic uint8 batches of the dataset's shapes (128x128 front camera, 120x160
GelSights), the tactile_vision variant, batch 16, the trainer's own step (`train_step`: fused
Adam, channels-last), float32 and bfloat16 autocast alternating step by step; medians. The
lite0 preset's fixed stacks remember no image here (`remember_images(False)`): every image is
new, as in a run's first epoch (later epochs of a branched collection find most in the memo).

End to end: `regrasp train`'s `examples_per_s` (reading, decoding into the cache, augmentation,
steps, validation every 500 iterations) for the cpu preset on DIR, or on 200 trials collected
into a temporary folder first, float32 and bfloat16 one after the other, and the paper's
9,000 x 16 schedule extrapolated from it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import torch

from regrasp.model.config import model_config, resolve_precision
from regrasp.model.network import VisuoTactileNet
from regrasp.train.config import TRAIN_PRESETS, TrainConfig
from regrasp.train.loop import train, train_step
from regrasp.train.setup import optimizer

PAPER_EXAMPLES = 9000 * 16
PRECISION_NAMES = ("fp32", "bf16")


def batch(n: int, device: torch.device) -> dict:
    g = torch.Generator().manual_seed(0)
    out = {
        k: torch.randint(0, 256, (n, 120, 160, 3), dtype=torch.uint8, generator=g)
        for k in (
            "tactile_left",
            "tactile_right",
            "tactile_left_background",
            "tactile_right_background",
        )
    }
    out["rgb"] = torch.randint(0, 256, (n, 128, 128, 3), dtype=torch.uint8, generator=g)
    out["action_vector"] = torch.randn(n, 12, generator=g)
    out["label"] = torch.randint(0, 2, (n,), generator=g).float()
    return {k: v.to(device) for k, v in out.items()}


def timed(fn, device: torch.device) -> float:
    if device.type == "cuda":
        torch.cuda.synchronize()
    t = time.perf_counter()
    fn()
    if device.type == "cuda":
        torch.cuda.synchronize()
    return time.perf_counter() - t


def bench(preset: str, device: torch.device, repeats: int) -> dict:
    """Training steps of both precisions alternating (one model each), then inference."""
    b16 = batch(16, device)
    steps = {}
    for precision in PRECISION_NAMES:
        torch.manual_seed(0)
        model = VisuoTactileNet(model_config(preset, "tactile_vision"))
        model.to(device, memory_format=torch.channels_last).train()
        model.remember_images(False)  # every image new, as in a run's first epoch
        opt = optimizer(TrainConfig(), model.parameters())
        gen = torch.Generator().manual_seed(0)

        def step(m=model, o=opt, p=precision, g=gen):
            return train_step(m, o, b16, g, p, device)

        steps[precision] = (model, step)
    times: dict[str, list[float]] = {p: [] for p in PRECISION_NAMES}
    for r in range(repeats + 1):  # the first round warms up
        for precision, (_, step) in steps.items():
            t = timed(step, device)
            if r:
                times[precision].append(t)
    model = steps["fp32"][0].eval()
    with torch.no_grad():
        infer_s = statistics.median(timed(lambda: model(b16), device) for _ in range(repeats))
        b1 = batch(1, device)
        single_s = statistics.median(timed(lambda: model(b1), device) for _ in range(repeats))
    train_rate = {p: 16 / statistics.median(t) for p, t in times.items()}
    return {
        "preset": preset,
        "backbone": model.cfg.backbone,
        "input_px": model.cfg.crop_px,
        "params_m": sum(p.numel() for p in model.parameters()) / 1e6,
        "train_examples_per_s_fp32": train_rate["fp32"],
        "train_examples_per_s_bf16": train_rate["bf16"],
        "bf16_train_speedup": train_rate["bf16"] / train_rate["fp32"],
        "inference_ms_per_example_batch16": 1000 * infer_s / 16,
        "inference_ms_single": 1000 * single_s,
    }


def end_to_end(data: Path, iterations: int) -> dict:
    """`train()` on ``data`` with the cpu preset, float32 then bfloat16."""
    out: dict = {"iterations": iterations, "default_precision": resolve_precision("auto")}
    with tempfile.TemporaryDirectory() as tmp:
        for precision in PRECISION_NAMES:
            cfg = replace(TRAIN_PRESETS["cpu"], iterations=iterations, precision=precision)
            m = train(data, Path(tmp) / precision, "tactile_vision", "cpu", cfg, progress=False)
            out[f"examples_per_s_{precision}"] = m["examples_per_s"]
            out[f"paper_schedule_min_{precision}"] = PAPER_EXAMPLES / m["examples_per_s"] / 60
    return out


def collected(tmp: str, trials: int) -> Path:
    import regrasp  # noqa: F401  (MUJOCO_GL)
    from regrasp.collect.protocol import CollectConfig
    from regrasp.collect.workers import collect
    from regrasp.sim.objects import load_object_set

    folder = Path(tmp) / "data"
    collect(
        load_object_set("train"),
        trials,
        folder,
        CollectConfig(objects="train", seed=7),
        workers=2,
        progress=False,
    )
    return folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--presets", nargs="+", default=["tiny", "cpu", "lite0", "paper"])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--data", type=Path, default=None, help="dataset for the end-to-end run")
    parser.add_argument("--train-iterations", type=int, default=1000, help="end to end (0: skip)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    results = [bench(p, device, args.repeats if p != "paper" else 3) for p in args.presets]
    e2e = None
    if args.train_iterations > 0:
        with tempfile.TemporaryDirectory() as tmp:
            data = args.data or collected(tmp, 200)
            e2e = end_to_end(data, args.train_iterations)
    if args.json:
        print(
            json.dumps(
                {
                    "device": str(device),
                    "threads": torch.get_num_threads(),
                    "results": results,
                    "train_end_to_end": e2e,
                },
                indent=2,
            )
        )
        return
    print(f"device {device}, {torch.get_num_threads()} threads")
    for r in results:
        print(
            f"{r['preset']:>6}: {r['backbone']} at {r['input_px']} px, {r['params_m']:.1f} M "
            f"params: train {r['train_examples_per_s_fp32']:.1f} examples/s float32, "
            f"{r['train_examples_per_s_bf16']:.1f} bfloat16 ({r['bf16_train_speedup']:.2f}x); "
            f"inference {r['inference_ms_per_example_batch16']:.1f} ms/example in batches of "
            f"16, {r['inference_ms_single']:.1f} ms alone"
        )
    if e2e:
        print(
            f"regrasp train, cpu preset, {e2e['iterations']} iterations: "
            f"{e2e['examples_per_s_fp32']:.0f} examples/s float32, "
            f"{e2e['examples_per_s_bf16']:.0f} bfloat16 (auto: {e2e['default_precision']}); "
            f"the paper's 9,000 x 16: {e2e['paper_schedule_min_fp32']:.1f} / "
            f"{e2e['paper_schedule_min_bf16']:.1f} min"
        )


if __name__ == "__main__":
    main()
