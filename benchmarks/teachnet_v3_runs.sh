#!/usr/bin/env bash
# TeachNet v3: data (64,000 pairs, 3 robot views), 3 seeds x {two_branch, human_only} at the
# same budget, evaluation (held-out subjects + task poses), summary (mean +- std, verdict).
#
# Everything is resumable: re-run the same command and it continues where it stopped
# (dataset shards in the manifest are skipped, training resumes after the last finished
# epoch from runs/*/last.safetensors, finished evaluations are kept).
#
#   nohup nice -n 19 bash benchmarks/teachnet_v3_runs.sh all > runs/logs/teachnet_v3.log 2>&1 &
#
# One stage / one run at a time:
#   bash benchmarks/teachnet_v3_runs.sh data
#   bash benchmarks/teachnet_v3_runs.sh train two_branch 0     # MODEL SEED
#   bash benchmarks/teachnet_v3_runs.sh eval two_branch 0
#   bash benchmarks/teachnet_v3_runs.sh summary
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-egl}"
CH="${CH:-.venv/bin/compliant-hand}"
PY="${PY:-.venv/bin/python}"
DATA="${DATA:-data/teachnet_v3}"
PAIRS="${PAIRS:-64000}"
EPOCHS="${EPOCHS:-30}"
SEEDS="${SEEDS:-0 1 2}"
TASK_POSES="${TASK_POSES:-data/teachnet_task_poses.npz}"
mkdir -p runs/logs runs/eval

data() { "$CH" teachnet dataset --pairs "$PAIRS" --out "$DATA" --workers 2; }

train() {  # MODEL SEED
  local t0=$SECONDS
  "$CH" teachnet train --data "$DATA" --out "runs/tn3_$1_s$2" --epochs "$EPOCHS" --seed "$2" --model "$1" --threads 2
  echo "train $1 seed $2: $((SECONDS - t0)) s this call"
}

evaluate() {  # MODEL SEED
  local out="runs/eval/tn3_$1_s$2.json"
  local ck="runs/tn3_$1_s$2/best.safetensors"
  local last="runs/tn3_$1_s$2/last.json"
  # only a finished run is evaluated (epoch == EPOCHS in last.json), and only once
  if [ -f "$out" ] && [ "$out" -nt "$ck" ]; then echo "kept $out"; return; fi
  "$PY" - "$last" "$EPOCHS" <<'PYEOF' || { echo "run $1 seed $2 not finished: not evaluated"; return; }
import json, sys
sys.exit(0 if json.load(open(sys.argv[1]))["epoch"] >= int(sys.argv[2]) else 1)
PYEOF
  "$CH" teachnet eval --data "$DATA" --split test --task-poses "$TASK_POSES" --checkpoint "$ck" --json "$out"
}

summary() {
  "$PY" benchmarks/teachnet_v3_summary.py runs/eval --shipped runs/eval/shipped.json
}

shipped() {
  local out=runs/eval/shipped.json
  [ -f "$out" ] || "$CH" teachnet eval --data "$DATA" --split test --task-poses "$TASK_POSES" \
      --baseline compliant_hand/vision/weights/teachnet_human_only.safetensors --json "$out"
}

case "${1:-all}" in
  data) data ;;
  train) train "$2" "$3" ;;
  eval) evaluate "$2" "$3" ;;
  shipped) shipped ;;
  summary) summary ;;
  all)
    data
    shipped
    for s in $SEEDS; do
      for m in two_branch human_only; do
        train "$m" "$s"
        evaluate "$m" "$s"
      done
    done
    summary
    ;;
  *) echo "usage: $0 [all|data|shipped|summary|train MODEL SEED|eval MODEL SEED]" >&2; exit 2 ;;
esac
