#!/usr/bin/env bash
# Options chosen on training objects with the planner's own success (docs/experiment_log.md,
# "Choosing on training objects"): every model folder in MODELS (trained with --folds K
# --fold F) with the paper's recipe on the training objects its validation fold held out, at
# GRASPS per object, the cylinder baseline on the same placements, and `regrasp compare` of
# every model against the first and against the cylinder. Two evaluations run at a time
# (2 cores): outcomes do not depend on it, wall-clock figures from here are not throughputs.
# Resumable (a finished evaluation is kept). Run from the repository root:
#   MODELS="runs/rounds/models/r3 runs/rounds/models/r3_fs" OUT=runs/heldout \
#     bash experiments/heldout_table.sh
set -euo pipefail
R=.venv/bin/regrasp
OUT=${OUT:-runs/heldout}
GRASPS=${GRASPS:-20}
read -r -a models <<< "${MODELS:?name the model folders, the reference first}"
mkdir -p "$OUT"
label() { echo "$1" | sed 's|/models/|_|; s|/|_|g'; }  # runs/rounds/models/r3: runs_rounds_r3

evaluate() {  # evaluate NAME HELD_OUT ARGS...: one evaluation, kept once finished
  local name=$1 held=$2; shift 2
  [ -f "$OUT/$name/metrics.json" ] && return 0
  $R evaluate --objects train --held-out "$held" --trials "$GRASPS" --out "$OUT/$name" \
    --no-progress "$@" > "$OUT/eval_$name.log" 2>&1
}

jobs=()
evaluate cylinder "${models[0]}" --policy cylinder & jobs+=($!)
for m in "${models[@]}"; do
  if [ "${#jobs[@]}" -ge 2 ]; then wait "${jobs[0]}"; jobs=("${jobs[@]:1}"); fi
  evaluate "$(label "$m")" "$m" --policy learned --checkpoint "$m" & jobs+=($!)
done
for j in "${jobs[@]}"; do wait "$j"; done
first=$(label "${models[0]}")
for m in "${models[@]}"; do
  name=$(label "$m")
  $R compare "$OUT/$name" "$OUT/cylinder" --json "$OUT/compare_${name}_cylinder.json"
  [ "$name" = "$first" ] && continue
  $R compare "$OUT/$name" "$OUT/$first" --json "$OUT/compare_${name}_$first.json"
done
