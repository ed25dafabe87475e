#!/usr/bin/env bash
# Counterfactual branches at an equal simulation budget (docs/evaluate.md): the paper's
# random protocol against --branches 4 and 16, each collection sized to the same wall-clock
# budget on 2 cores (SCALE=1: about 2.3 minutes each; SCALE=13: about 30), then one model
# each, its counterfactual replay and its Table 2 (the paper's recipe). Resumable: every
# stage keeps what it finished. Run from the repository root after `make .venv/.installed`:
#   SCALE=1 RUNS=runs/budget bash tools/branch_budget.sh
set -euo pipefail
R=.venv/bin/regrasp
B=${RUNS:-runs/budget}
S=${SCALE:-1}
mkdir -p "$B"
# trials per protocol at SCALE 1: 0.396 s, 0.225 s and 0.179 s per labelled regrasp
# (benchmarks/bench_branching.py) give the same collection time
declare -A N=([k1]=600 [k4]=264 [k16]=83)
declare -A K=([k1]=1 [k4]=4 [k16]=16)
for p in k1 k4 k16; do
  if [ ! -f "$B/$p.collect_s" ]; then
    start=$(date +%s.%N)
    $R collect --objects train --trials $((N[$p] * S)) --workers 2 --seed 11 \
      --branches "${K[$p]}" --out "$B/data_$p" --no-progress > "$B/$p.collect.log" 2>&1
    echo "$(date +%s.%N) - $start" | bc > "$B/$p.collect_s"
  fi
done
for p in k1 k4 k16; do
  [ -f "$B/models/$p/metrics.json" ] || $R train "$B/data_$p" --variant tactile_vision \
    --preset cpu --iterations 1000 --folds 5 --fold 0 --out "$B/models/$p" --no-progress \
    > "$B/$p.train.log" 2>&1
done
for p in k1 k4 k16; do
  [ -f "$B/oracle_$p/oracle.json" ] || $R oracle --objects easy hard --starts 1 --actions 20 \
    --checkpoint "$B/models/$p" --out "$B/oracle_$p" --workers 2 --no-progress \
    > "$B/$p.oracle.log" 2>&1
  for s in easy hard; do
    [ -f "$B/table2_$p/$s/metrics.json" ] || $R evaluate --objects "$s" --policy learned \
      --checkpoint "$B/models/$p" --trials 3 --out "$B/table2_$p/$s" --no-progress \
      > "$B/$p.$s.log" 2>&1
  done
done
$R results "$B"
