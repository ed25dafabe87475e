#!/usr/bin/env bash
# The measurement of experiments/onpolicy_rounds.sh's models (docs/experiment_log.md, "Repeated on-policy
# rounds"): the last model (r$ROUNDS) with the paper's recipe on easy, hard and the rule-book
# objects at GRASPS per object, a vision-only model trained on the same data, the cylinder
# baseline on the same placements, the paired differences (`regrasp compare`), the last
# model's counterfactual replay (best of 40), and every earlier round's model at CURVE_GRASPS
# per object on easy and hard (the learning curve). LAST names another model folder under
# $RUNS/models to measure in r$ROUNDS's place (e.g. r$ROUNDS trained longer). Two
# evaluations run at a time (2 cores):
# outcomes do not depend on it, wall-clock figures from here are not throughputs. Resumable.
#   RUNS=runs/rounds bash experiments/rounds_table2.sh
set -euo pipefail
R=.venv/bin/regrasp
B=${RUNS:-runs/rounds}
ROUNDS=${ROUNDS:-3}
GRASPS=${GRASPS:-20}
CURVE_GRASPS=${CURVE_GRASPS:-5}
FINAL_ITER=${FINAL_ITER:-3000}
SETS=(easy hard docs/objects/rulebook.yaml)
last=${LAST:-r$ROUNDS}
data=()
for r in $(seq 0 "$ROUNDS"); do data+=("$B/data_r$r"); done

set_name() { basename "$1" .yaml; }

evaluate() {  # evaluate NAME SET GRASPS ARGS...: one Table 2 cell, kept once finished
  local name=$1 set=$2 grasps=$3; shift 3
  local out="$B/table2_$name/$(set_name "$set")"
  [ -f "$out/metrics.json" ] && return 0
  $R evaluate --objects "$set" --trials "$grasps" --out "$out" --no-progress "$@" \
    > "$B/eval_${name}_$(set_name "$set").log" 2>&1
}

vision() {  # the vision-only model on the same data, then its Table 2
  local extra=()
  [ -f "$B/models/vision/checkpoint.pt" ] && extra+=(--resume)
  [ -f "$B/models/vision/metrics.json" ] || $R train "${data[@]}" --variant vision \
    --preset cpu --iterations "$FINAL_ITER" --folds 5 --fold 0 --out "$B/models/vision" \
    --no-progress "${extra[@]}" > "$B/train_vision.log" 2>&1
  for s in "${SETS[@]}"; do
    evaluate vision "$s" "$GRASPS" --policy learned --checkpoint "$B/models/vision"
  done
}

others() {  # the last model, the baseline, the replay and the learning curve
  for s in "${SETS[@]}"; do
    evaluate "$last" "$s" "$GRASPS" --policy learned --checkpoint "$B/models/$last"
    evaluate cylinder "$s" "$GRASPS" --policy cylinder
  done
  [ -f "$B/oracle_$last/oracle.json" ] || $R oracle --objects easy hard --starts 1 \
    --actions 40 --checkpoint "$B/models/$last" --out "$B/oracle_$last" --workers 1 \
    --no-progress > "$B/oracle_$last.log" 2>&1
  for r in $(seq 0 $((ROUNDS - 1))); do
    for s in easy hard; do
      evaluate "r$r" "$s" "$CURVE_GRASPS" --policy learned --checkpoint "$B/models/r$r"
    done
  done
}

vision & v=$!
others
wait $v
for s in "${SETS[@]}"; do  # paired by placement
  n=$(set_name "$s")
  for m in $( (seq 0 "$ROUNDS" | sed 's/^/r/'; echo "$last") | sort -u) vision; do
    [ -d "$B/table2_$m/$n" ] || continue
    $R compare "$B/table2_$m/$n" "$B/table2_cylinder/$n" --json "$B/compare_${m}_cylinder_$n.json"
  done
  $R compare "$B/table2_$last/$n" "$B/table2_vision/$n" --json "$B/compare_${last}_vision_$n.json"
done
$R results "$B"
