"""Decision latency: fast (state encoded once) vs naive (whole network per candidate)
scoring of N candidates, and the achieved FLOP rate against this machine's matmul rate."""

from __future__ import annotations

import statistics
import time

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from regrasp import fields as F
from regrasp.model.config import model_config, resolve_precision
from regrasp.model.network import VisuoTactileNet
from regrasp.plan.actions import action_vectors, sample_candidates
from regrasp.plan.scoring import FastScorer, naive_probabilities


def median_s(fn, repeats: int) -> float:
    """Median seconds of ``repeats`` calls of ``fn``, after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def matmul_gflops(dtype: torch.dtype = torch.float32, repeats: int = 5) -> float:
    """This machine's rate on the planner's shape: (5000 x 1024) @ (1024 x 1024)."""
    a, b = torch.randn(5000, 1024).to(dtype), torch.randn(1024, 1024).to(dtype)
    return 2 * 5000 * 1024 * 1024 / median_s(lambda: a @ b, repeats) / 1e9


def _flops(fn) -> int:
    with FlopCounterMode(display=False) as counter:
        fn()
    return counter.get_total_flops()


def synthetic_state(seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    tactile = (*F.TACTILE.values(), *F.TACTILE_BACKGROUND.values())
    s = {k: torch.randint(0, 256, (120, 160, 3), dtype=torch.uint8, generator=g) for k in tactile}
    s[F.RGB] = torch.randint(0, 256, (128, 128, 3), dtype=torch.uint8, generator=g)
    return s


def plan_bench(
    preset: str, candidates: int, repeats: int = 3, naive_limit: int | None = None
) -> dict:
    """Measured on a randomly initialised tactile_vision model (speed does not depend on the
    weights). The naive scorer runs on at most ``naive_limit`` candidates and is scaled up."""
    torch.manual_seed(0)
    model = VisuoTactileNet(model_config(preset, "tactile_vision")).eval()
    state = synthetic_state()
    cands = sample_candidates(
        np.random.default_rng(0),
        candidates - min(100, candidates // 50),
        min(100, candidates // 50),
    )
    vectors = action_vectors(cands, np.array([0.0, 0.0, 0.05, 0.0]), 10.0)
    scorers = {p: FastScorer(model, precision=p) for p in ("fp32", "bf16")}
    fast_s, scoring_s = {}, {}
    for p, scorer in scorers.items():
        fast_s[p] = median_s(lambda sc=scorer: sc.probabilities(state, vectors), repeats)
        encoded = scorer.encode(state)
        scoring_s[p] = median_s(lambda sc=scorer, e=encoded: sc.probabilities(e, vectors), repeats)
    fp32 = scorers["fp32"]
    flops = _flops(lambda: fp32.probabilities(state, vectors))
    encoded = fp32.encode(state)
    scoring_flops = _flops(lambda: fp32.probabilities(encoded, vectors))
    limit = naive_limit or (48 if preset == "paper" else candidates)
    k = min(limit, candidates)
    naive_k_s = median_s(lambda: naive_probabilities(model, state, vectors[:k]), 1)
    naive_s = naive_k_s * candidates / k
    peak = {"fp32": matmul_gflops(torch.float32), "bf16": matmul_gflops(torch.bfloat16)}
    default = resolve_precision("auto")
    return {
        "preset": preset,
        "candidates": candidates,
        "precision": default,  # what the planner uses here (auto)
        "fast_ms_per_decision": 1000 * fast_s[default],
        "fast_fp32_ms_per_decision": 1000 * fast_s["fp32"],
        "fast_bf16_ms_per_decision": 1000 * fast_s["bf16"],
        "bf16_speedup": fast_s["fp32"] / fast_s["bf16"],
        "scoring_fp32_ms": 1000 * scoring_s["fp32"],
        "scoring_bf16_ms": 1000 * scoring_s["bf16"],
        "naive_ms_per_decision": 1000 * naive_s,
        "naive_measured_on": k,
        "speedup": naive_s / fast_s[default],
        "fast_gflop_per_decision": flops / 1e9,
        "fast_gflop_per_s": flops / fast_s[default] / 1e9,
        "matmul_gflop_per_s": peak["fp32"],
        "bf16_matmul_gflop_per_s": peak["bf16"],
        # the whole decision, and the candidate scoring alone, against this machine's matmul
        # rate in the precision used
        "fraction_of_matmul_rate": flops / fast_s[default] / 1e9 / peak[default],
        "scoring_fraction_of_matmul_rate": scoring_flops / scoring_s[default] / 1e9 / peak[default],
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
        f"per decision in {r['precision']} (fp32 {r['fast_fp32_ms_per_decision']:.1f} ms, "
        f"bf16 {r['fast_bf16_ms_per_decision']:.1f} ms: {r['bf16_speedup']:.2f}x), naive "
        f"{r['naive_ms_per_decision']:.0f} ms{scaled}: {r['speedup']:.0f}x; fast path "
        f"{r['fast_gflop_per_decision']:.2f} GFLOP at {r['fast_gflop_per_s']:.1f} GFLOP/s = "
        f"{r['fraction_of_matmul_rate']:.0%} of this machine's {r['precision']} matmul rate "
        f"(fp32 {r['matmul_gflop_per_s']:.0f}, bf16 {r['bf16_matmul_gflop_per_s']:.0f} "
        f"GFLOP/s); candidate scoring alone {r['scoring_fraction_of_matmul_rate']:.0%} "
        f"({r['threads']} threads)"
    )
