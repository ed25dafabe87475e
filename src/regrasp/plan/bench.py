"""Decision latency: fast (state encoded once) vs naive (whole network per candidate)
scoring of N candidates, and the achieved FLOP rate against this machine's matmul rate."""

from __future__ import annotations

import statistics
import time

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from regrasp import fields as F
from regrasp.model.config import model_config
from regrasp.model.network import VisuoTactileNet
from regrasp.plan.actions import action_vectors, sample_candidates
from regrasp.plan.scoring import FastScorer, naive_probabilities


def _median_s(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def matmul_gflops(n: int = 1024, repeats: int = 5) -> float:
    a, b = torch.randn(n, n), torch.randn(n, n)
    return 2 * n**3 / _median_s(lambda: a @ b, repeats) / 1e9


def synthetic_state(seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    tactile = (*F.TACTILE.values(), *F.TACTILE_BACKGROUND.values())
    s = {k: torch.randint(0, 256, (120, 160, 3), dtype=torch.uint8, generator=g) for k in tactile}
    s[F.RGB] = torch.randint(0, 256, (128, 128, 3), dtype=torch.uint8, generator=g)
    return s


def plan_bench(preset: str, candidates: int, repeats: int = 3,
               naive_limit: int | None = None) -> dict:  # fmt: skip
    """Measured on a randomly initialised tactile_vision model (speed does not depend on the
    weights). The naive scorer runs on at most ``naive_limit`` candidates and is scaled up."""
    torch.manual_seed(0)
    model = VisuoTactileNet(model_config(preset, "tactile_vision")).eval()
    state = synthetic_state()
    cands = sample_candidates(np.random.default_rng(0), candidates - min(100, candidates // 50),
                              min(100, candidates // 50))  # fmt: skip
    vectors = action_vectors(cands, np.array([0.0, 0.0, 0.05, 0.0]), 10.0)
    scorer = FastScorer(model)
    fast_s = _median_s(lambda: scorer.probabilities(state, vectors), repeats)
    with FlopCounterMode(display=False) as counter:
        scorer.probabilities(state, vectors)
    flops = counter.get_total_flops()
    limit = naive_limit or (48 if preset == "paper" else candidates)
    k = min(limit, candidates)
    naive_k_s = _median_s(lambda: naive_probabilities(model, state, vectors[:k]), 1)
    naive_s = naive_k_s * candidates / k
    peak = matmul_gflops()
    return {
        "preset": preset,
        "candidates": candidates,
        "fast_ms_per_decision": 1000 * fast_s,
        "naive_ms_per_decision": 1000 * naive_s,
        "naive_measured_on": k,
        "speedup": naive_s / fast_s,
        "fast_gflop_per_decision": flops / 1e9,
        "fast_gflop_per_s": flops / fast_s / 1e9,
        "matmul_gflop_per_s": peak,
        "fraction_of_matmul_rate": flops / fast_s / 1e9 / peak,
        "threads": torch.get_num_threads(),
    }


def format_result(r: dict) -> str:
    scaled = (
        ""
        if r["naive_measured_on"] == r["candidates"]
        else (f" (measured on {r['naive_measured_on']} candidates, scaled up)")
    )
    return (
        f"{r['preset']}: {r['candidates']} candidates, fast {r['fast_ms_per_decision']:.1f} ms "
        f"per decision, naive {r['naive_ms_per_decision']:.0f} ms{scaled}: "
        f"{r['speedup']:.0f}x; fast path {r['fast_gflop_per_decision']:.2f} GFLOP at "
        f"{r['fast_gflop_per_s']:.1f} GFLOP/s = {r['fraction_of_matmul_rate']:.0%} of this "
        f"machine's {r['matmul_gflop_per_s']:.1f} GFLOP/s float32 matmul ({r['threads']} threads)"
    )
