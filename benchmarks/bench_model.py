"""Model benchmark: training examples/s per preset and inference ms per example, on this
machine's CPU (or a GPU when there is one).

    .venv/bin/python benchmarks/bench_model.py [--json] [--presets tiny cpu paper]

Synthetic uint8 batches of the dataset's shapes (128x128 front camera, 120x160 GelSights), the
tactile_vision variant, batch 16, Adam; medians over repeats. This measures the model alone:
`regrasp train` also reads and decompresses examples (see its examples_per_s).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import torch

from regrasp.model.config import model_config
from regrasp.model.network import VisuoTactileNet


def batch(n: int, device: torch.device) -> dict:
    g = torch.Generator().manual_seed(0)
    out = {k: torch.randint(0, 256, (n, 120, 160, 3), dtype=torch.uint8, generator=g)
           for k in ("tactile_left", "tactile_right", "tactile_left_background",
                     "tactile_right_background")}  # fmt: skip
    out["rgb"] = torch.randint(0, 256, (n, 128, 128, 3), dtype=torch.uint8, generator=g)
    out["action_vector"] = torch.randn(n, 12, generator=g)
    out["label"] = torch.randint(0, 2, (n,), generator=g).float()
    return {k: v.to(device) for k, v in out.items()}


def median_time(fn, repeats: int, device: torch.device) -> float:
    fn()
    times = []
    for _ in range(repeats):
        if device.type == "cuda":
            torch.cuda.synchronize()
        t = time.perf_counter()
        fn()
        if device.type == "cuda":
            torch.cuda.synchronize()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench(preset: str, device: torch.device, repeats: int) -> dict:
    model = VisuoTactileNet(model_config(preset, "tactile_vision")).to(device)
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    b16 = batch(16, device)

    def step():
        loss = torch.nn.functional.binary_cross_entropy_with_logits(model(b16), b16["label"])
        opt.zero_grad()
        loss.backward()
        opt.step()

    model.train()
    train_s = median_time(step, repeats, device)
    model.eval()
    with torch.no_grad():
        infer_s = median_time(lambda: model(b16), repeats, device)
        b1 = batch(1, device)
        single_s = median_time(lambda: model(b1), repeats, device)
    return {
        "preset": preset,
        "backbone": model.cfg.backbone,
        "input_px": model.cfg.crop_px,
        "params_m": sum(p.numel() for p in model.parameters()) / 1e6,
        "train_examples_per_s": 16 / train_s,
        "inference_ms_per_example_batch16": 1000 * infer_s / 16,
        "inference_ms_single": 1000 * single_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--presets", nargs="+", default=["tiny", "cpu", "paper"])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    results = [bench(p, device, args.repeats if p != "paper" else 2) for p in args.presets]
    if args.json:
        print(json.dumps({"device": str(device), "threads": torch.get_num_threads(),
                          "results": results}, indent=2))  # fmt: skip
        return
    print(f"device {device}, {torch.get_num_threads()} threads")
    for r in results:
        print(f"{r['preset']:>6}: {r['backbone']} at {r['input_px']} px, {r['params_m']:.1f} M "
              f"params: train {r['train_examples_per_s']:.1f} examples/s; inference "
              f"{r['inference_ms_per_example_batch16']:.1f} ms/example in batches of 16, "
              f"{r['inference_ms_single']:.1f} ms alone")  # fmt: skip


if __name__ == "__main__":
    main()
