#!/usr/bin/env bash
# Reproduces the shipped robot-view checkpoint, its evaluation and its model card from a clean
# checkout (about 3.5 h on a 2-core CPU: data ~25 min, training ~155 min on one thread, the
# first 88 min beside the cross-specimen run, evaluation ~20 min). The shipped run trained 11
# epochs, then resumed to 17 (`--resume --epochs 17`): the same steps as the one run below.
set -euo pipefail
cd "$(dirname "$0")/../../.."
DATA=${DATA:-data/robot_specimen}
OOD=${OOD:-data/bench_ood}
RUN=${RUN:-runs/robot}
CKPT="$RUN/effnetv2b0_robot_roi64.pt"
mkdir -p "$RUN"
silsim dataset --scene robot --out "$DATA" --sequences 96 --seed 0
silsim dataset --out "$OOD" --sequences 3 --seed 7 --size 256
silsim train --data "$DATA" --out "$CKPT" --size 64 --roi-mm 16 --calibrate --threads 1 \
  --epochs 17
silsim evaluate --data "$DATA" --model "$CKPT" --out "$RUN/eval" --perturb --perturb-frames 600 \
  --comparators all --ood-data "$OOD" --threads 1 --quiet
silsim bench perception --model "$CKPT" --sizes 64,128 --frame-px 256 --json > "$RUN/bench.json"
python -m perception.evaluation.model_card --checkpoint "$CKPT" --metrics "$RUN/eval/metrics.json" \
  --bench "$RUN/bench.json" --notes perception/models/robot/NOTES.md \
  --commands perception/models/robot/reproduce.sh --out "$RUN/MODEL_CARD.md"
