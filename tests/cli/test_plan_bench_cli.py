"""`regrasp plan-bench` runs and reports both scorers."""

from __future__ import annotations

import json

from regrasp.cli.main import main


def test_plan_bench_json(capsys):
    assert main(["plan-bench", "--preset", "tiny", "--candidates", "200", "--repeats", "1",
                 "--json"]) == 0  # fmt: skip
    r = json.loads(capsys.readouterr().out.strip())
    assert r["candidates"] == 200 and r["naive_measured_on"] == 200
    assert r["fast_ms_per_decision"] > 0 and r["speedup"] > 0  # timings: make bench
    assert 0 < r["fraction_of_matmul_rate"] and r["fast_gflop_per_decision"] > 0
    assert r["precision"] in ("fp32", "bf16") and r["bf16_speedup"] > 0
    assert r["fast_ms_per_decision"] == r[f"fast_{r['precision']}_ms_per_decision"]
    assert r["bf16_matmul_gflop_per_s"] > 0 and 0 < r["scoring_fraction_of_matmul_rate"]
    assert main(["plan-bench", "--candidates", "0"]) == 2
    assert "--candidates must be at least 1" in capsys.readouterr().err
