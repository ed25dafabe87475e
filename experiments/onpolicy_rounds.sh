#!/usr/bin/env bash
# Repeated on-policy counterfactual rounds (docs/experiment_log.md, "Repeated on-policy rounds"):
# STATES0 random first grasps branched 16 ways and a model trained on them; then ROUNDS times:
# ROUND_STATES states that the latest model's own policy reaches (after 1-11 of its closes)
# branched 16 ways, and a model trained from scratch on all the data so far (ITER
# iterations; the last one FINAL_ITER). FORCE_SWEEP of every state's 16 branches regrasp in
# place at swept forces (`collect --force-sweep`; 0, the recipe: all 16 random). Every
# stage's wall-clock seconds go to $RUNS/timing.json: the recipe's cost is their sum.
# ENSEMBLE=K (1, the recipe: none) adds models/r$ROUNDS_ensK: the last model and K-1 more
# trained the same way from their own initialisations (`train --ensemble K --ensemble-sample
# all --first-member`), their calibrated predictions averaged; ENSEMBLE_SAMPLE=seeds (all)
# gives each member its own batch order and crops too (models/r$ROUNDS_seedsK: retrainings
# of the same splits). THREADS (2): every training's PyTorch threads, fixed so that the
# weights do not depend on what else runs at its start. OBJECT_COLOUR=random (own, the
# recipe: each object in its own colour) paints each trial's object a colour of its own
# (`collect --object-colour`). SEED (11): the first collection's seed, round r's SEED + r.
# HALF_TURN=1 (0, the recipe) trains every model with `--half-turn` (`model.symmetry`), so the
# on-policy rounds are reached by such models too.
# Resumable: every stage keeps what it finished. Run from the repository root after
# `make .venv/.installed`:
#   RUNS=runs/rounds bash experiments/onpolicy_rounds.sh
# then evaluate the last model (runs/rounds/models/r$ROUNDS) with the paper's recipe.
set -euo pipefail
R=.venv/bin/regrasp
B=${RUNS:-runs/rounds}
STATES0=${STATES0:-600}
ROUND_STATES=${ROUND_STATES:-160}
ROUNDS=${ROUNDS:-3}
ITER=${ITER:-1000}
FINAL_ITER=${FINAL_ITER:-3000}
FORCE_SWEEP=${FORCE_SWEEP:-0}
ENSEMBLE=${ENSEMBLE:-1}
ENSEMBLE_SAMPLE=${ENSEMBLE_SAMPLE:-all}
THREADS=${THREADS:-2}
OBJECT_COLOUR=${OBJECT_COLOUR:-own}
SEED=${SEED:-11}
HALF_TURN=${HALF_TURN:-0}
network=()
[ "$HALF_TURN" = 1 ] && network+=(--half-turn)
mkdir -p "$B/models"

timed() {  # timed NAME CMD...: run CMD once, its wall-clock seconds in $B/NAME.s
  local name=$1; shift
  [ -f "$B/$name.s" ] && return 0
  local start; start=$(date +%s.%N)
  "$@" > "$B/$name.log" 2>&1
  echo "$(date +%s.%N) - $start" | bc > "$B/$name.s"
}

train() {  # train NAME ITERATIONS DATA...: the paper's network and loss, fold 0 of 5
  local name=$1 iterations=$2; shift 2
  local extra=()
  [ -f "$B/models/$name/checkpoint.pt" ] && extra+=(--resume)
  [ -f "$B/models/$name/metrics.json" ] && return 0
  rm -f "$B/train_$name.s"
  timed "train_$name" $R train "$@" --variant tactile_vision --preset cpu \
    --iterations "$iterations" --folds 5 --fold 0 --out "$B/models/$name" --no-progress \
    --threads "$THREADS" "${network[@]}" "${extra[@]}"
}

timed collect_r0 $R collect --objects train --trials "$STATES0" --workers 2 --seed "$SEED" \
  --branches 16 --force-sweep "$FORCE_SWEEP" --object-colour "$OBJECT_COLOUR" \
  --out "$B/data_r0" --no-progress
data=("$B/data_r0")
iterations=$ITER
[ "$ROUNDS" = 0 ] && iterations=$FINAL_ITER
train r0 "$iterations" "${data[@]}"
for r in $(seq 1 "$ROUNDS"); do
  timed "collect_r$r" $R collect --objects train --trials "$ROUND_STATES" --workers 2 \
    --seed $((SEED + r)) --branches 16 --force-sweep "$FORCE_SWEEP" \
    --object-colour "$OBJECT_COLOUR" --policy "$B/models/r$((r - 1))" --out "$B/data_r$r" \
    --no-progress
  data+=("$B/data_r$r")
  iterations=$ITER
  [ "$r" = "$ROUNDS" ] && iterations=$FINAL_ITER
  train "r$r" "$iterations" "${data[@]}"
done
if [ "$ENSEMBLE" -gt 1 ]; then  # the last model's data, schedule and split, K members
  e="r${ROUNDS}_ens$ENSEMBLE"
  [ "$ENSEMBLE_SAMPLE" = seeds ] && e="r${ROUNDS}_seeds$ENSEMBLE"
  timed "train_$e" $R train "${data[@]}" --variant tactile_vision --preset cpu \
    --iterations "$iterations" --folds 5 --fold 0 --ensemble "$ENSEMBLE" \
    --ensemble-sample "$ENSEMBLE_SAMPLE" \
    --first-member "$B/models/r$ROUNDS" --out "$B/models/$e" --threads "$THREADS" \
    "${network[@]}" --no-progress
fi
{  # every stage's seconds and their sum
  echo "{"
  for f in "$B"/*.s; do n=$(basename "$f" .s); echo "  \"$n\": $(cat "$f"),"; done
  echo "  \"total_s\": $(cat "$B"/*.s | paste -sd+ | bc)"
  echo "}"
} > "$B/timing.json"
cat "$B/timing.json"
