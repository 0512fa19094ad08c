#!/usr/bin/env bash
# Reproduces the shipped checkpoint, its evaluation and its model card from a clean checkout
# (about 2.5 h on a 2-core CPU: dataset ~10 min, training ~80 min, evaluation ~15 min).
set -euo pipefail
cd "$(dirname "$0")/../../.."
DATA=${DATA:-data/paper128}
RUN=${RUN:-runs/shipped}
CKPT="$RUN/effnetv2b0_force_128.pt"
mkdir -p "$RUN"
silsim dataset --out "$DATA" --sequences 40 --seed 0
silsim train --data "$DATA" --out "$CKPT" --size 128 --batch-size 16 --seed 0 --threads 1 \
  --epochs "${EPOCHS:-19}"
silsim evaluate --data "$DATA" --model "$CKPT" --out "$RUN/eval" --perturb --threads 1 --quiet
silsim bench perception --model "$CKPT" --json > "$RUN/bench.json"
python examples/stiffness_floor.py --json > "$RUN/stiffness_floor.json"
python -m perception.evaluation.model_card --checkpoint "$CKPT" --metrics "$RUN/eval/metrics.json" \
  --bench "$RUN/bench.json" --floor "$RUN/stiffness_floor.json" \
  --notes perception/models/bench/NOTES.md --commands perception/models/bench/reproduce.sh \
  --out "$RUN/MODEL_CARD.md"
