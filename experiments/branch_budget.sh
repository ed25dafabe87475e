#!/usr/bin/env bash
# Counterfactual branches at an equal simulation budget (docs/experiment_log.md): the paper's
# random protocol against --branches 4 and 16, each collection sized to the same wall-clock
# budget on 2 cores (SCALE=1: about 2.3 minutes each on the Intel Xeon of
# benchmarks/bench_branching.py; SCALE=13: about 30), then one model each (and with RANK=W
# one more per branched protocol, trained with the within-state ranking term of weight W),
# its counterfactual replay and its Table 2 (the paper's recipe, GRASPS per object).
# Resumable: every stage keeps what it finished. Run from the repository root after
# `make .venv/.installed`:
#   SCALE=1 RUNS=runs/budget bash experiments/branch_budget.sh
#   SCALE=13 ARMS="k16 k1" RANK=1 GRASPS=5 RUNS=runs/budget30 bash experiments/branch_budget.sh
# ONPOLICY=M (a model of the run, e.g. k16) adds an on-policy round of ONPOLICY_TRIALS (160 by
# default: about 8 minutes at 16 branches) with --branches ONPOLICY_BRANCHES: 16 by default,
# the states M's policy reaches, each branched 16 ways; 1, the paper's own round, a random first
# grasp and M's regrasp of it. Then a model trained on M's data and it, and its evaluations.
set -euo pipefail
R=.venv/bin/regrasp
B=${RUNS:-runs/budget}
S=${SCALE:-1}
ARMS=${ARMS:-"k1 k4 k16"}
RANK=${RANK:-0}
GRASPS=${GRASPS:-3}
mkdir -p "$B"
echo "{\"scale\": $S}" > "$B/budget.json"  # read by experiments/budget_figure.py
# trials per protocol at SCALE 1: 0.396 s, 0.225 s and 0.179 s per labelled regrasp
# (benchmarks/bench_branching.py) give the same collection time
declare -A N=([k1]=600 [k4]=264 [k16]=83)
declare -A K=([k1]=1 [k4]=4 [k16]=16)
models=()
for p in $ARMS; do  # each protocol's data, models and evaluations before the next one's
  if [ ! -f "$B/$p.collect_s" ]; then
    start=$(date +%s.%N)
    $R collect --objects train --trials $((N[$p] * S)) --workers 2 --seed 11 \
      --branches "${K[$p]}" --out "$B/data_$p" --no-progress > "$B/$p.collect.log" 2>&1
    echo "$(date +%s.%N) - $start" | bc > "$B/$p.collect_s"
  fi
  arm=("$p")
  if [ "$RANK" != 0 ] && [ "${K[$p]}" -gt 1 ]; then arm+=("${p}_rank"); fi
  for m in "${arm[@]}"; do
    extra=()
    if [ "$m" != "$p" ]; then extra=(--rank-weight "$RANK"); fi
    if [ -f "$B/models/$m/checkpoint.pt" ]; then extra+=(--resume); fi
    [ -f "$B/models/$m/metrics.json" ] || $R train "$B/data_$p" --variant tactile_vision \
      --preset cpu --iterations 1000 --folds 5 --fold 0 --out "$B/models/$m" --no-progress \
      "${extra[@]}" > "$B/$m.train.log" 2>&1
    [ -f "$B/oracle_$m/oracle.json" ] || $R oracle --objects easy hard --starts 1 \
      --actions 20 --checkpoint "$B/models/$m" --out "$B/oracle_$m" --workers 2 \
      --no-progress > "$B/$m.oracle.log" 2>&1
    for s in easy hard; do
      [ -f "$B/table2_$m/$s/metrics.json" ] || $R evaluate --objects "$s" --policy learned \
        --checkpoint "$B/models/$m" --trials "$GRASPS" --out "$B/table2_$m/$s" \
        --no-progress > "$B/$m.$s.log" 2>&1
    done
  done
  models+=("${arm[@]}")
done
if [ -n "${ONPOLICY:-}" ]; then  # an on-policy round of model ONPOLICY's regrasps
  o=${ONPOLICY}_onpolicy
  $R collect --objects train --trials "${ONPOLICY_TRIALS:-160}" --workers 2 --seed 12 \
    --branches "${ONPOLICY_BRANCHES:-16}" --policy "$B/models/$ONPOLICY" --out "$B/data_$o" \
    --no-progress > "$B/$o.collect.log" 2>&1
  extra=()
  if [ -f "$B/models/$o/checkpoint.pt" ]; then extra+=(--resume); fi
  [ -f "$B/models/$o/metrics.json" ] || $R train "$B/data_${ONPOLICY%_rank}" "$B/data_$o" \
    --variant tactile_vision --preset cpu --iterations 1000 --folds 5 --fold 0 \
    --out "$B/models/$o" --no-progress "${extra[@]}" > "$B/$o.train.log" 2>&1
  [ -f "$B/oracle_$o/oracle.json" ] || $R oracle --objects easy hard --starts 1 --actions 20 \
    --checkpoint "$B/models/$o" --out "$B/oracle_$o" --workers 2 --no-progress \
    > "$B/$o.oracle.log" 2>&1
  for s in easy hard; do
    [ -f "$B/table2_$o/$s/metrics.json" ] || $R evaluate --objects "$s" --policy learned \
      --checkpoint "$B/models/$o" --trials "$GRASPS" --out "$B/table2_$o/$s" --no-progress \
      > "$B/$o.$s.log" 2>&1
  done
  models+=("$o")
fi
for s in easy hard; do  # the baseline on the same placements, for the paired differences
  [ -f "$B/table2_cylinder/$s/metrics.json" ] || $R evaluate --objects "$s" --policy cylinder \
    --trials "$GRASPS" --out "$B/table2_cylinder/$s" --no-progress > "$B/cylinder.$s.log" 2>&1
done
for m in "${models[@]}"; do  # paired by placement: each model against the baseline and k1
  for s in easy hard; do
    $R compare "$B/table2_$m/$s" "$B/table2_cylinder/$s" --json "$B/compare_${m}_cylinder_$s.json"
    if [ "$m" != k1 ] && [ -d "$B/table2_k1/$s" ]; then
      $R compare "$B/table2_$m/$s" "$B/table2_k1/$s" --json "$B/compare_${m}_k1_$s.json"
    fi
  done
done
$R results "$B"
