#!/usr/bin/env bash
# Reproduces the shipped robot-view checkpoint, its evaluation and its model card from a clean
# checkout (about 6 h 35 min on a 2-core CPU: data ~25 min, training ~254 + 40 + 33 min on one
# thread, evaluation ~40 min). The base run went over three sessions: 17 epochs at lr 5e-4
# without precise BN, 5 more at 1.5e-4, then on with precise BN (the default) until early
# stopping; `--resume` takes the same steps as an unbroken run, so these three commands give
# its weights. The shipped weights are the base fine-tuned for 5 epochs with the rigid
# augmentation and appearance randomisation on 30 % of the crops (best: epoch 2), fine-tuned
# again for 4 epochs with the nuisances on half the crops, haze drawn 3 times as often as each
# other kind (best: epoch 4), then recalibrated on the int8 path with the out-of-distribution
# cut at the calibration half's conformal 99 % Mahalanobis distance, then once more for reading
# each crop with its left-right mirror (the live loop reads without it, on the first fit).
set -euo pipefail
cd "$(dirname "$0")/../../.."
DATA=${DATA:-data/robot_specimen}
OOD=${OOD:-data/bench_ood}
RUN=${RUN:-runs/robot}
BASE="$RUN/effnetv2b0_robot_roi64_base.pt"
RIGID="$RUN/effnetv2b0_robot_roi64_rigid.pt"
TUNED="$RUN/effnetv2b0_robot_roi64_tuned.pt"
PLAIN="$RUN/effnetv2b0_robot_roi64_plain.pt"
CKPT="$RUN/effnetv2b0_robot_roi64.pt"
mkdir -p "$RUN"
silsim dataset --scene robot --out "$DATA" --sequences 96 --seed 0
silsim dataset --out "$OOD" --sequences 3 --seed 7 --size 256
TRAIN=(silsim train --data "$DATA" --size 64 --roi-mm 16 --calibrate --threads 1)
"${TRAIN[@]}" --out "$BASE" --epochs 17 --precise-bn-batches 0
"${TRAIN[@]}" --out "$BASE" --epochs 22 --precise-bn-batches 0 --resume --set-lr 1.5e-4
"${TRAIN[@]}" --out "$BASE" --epochs 40 --resume  # early-stops after epoch 29 (best: 19)
"${TRAIN[@]}" --out "$RIGID" --epochs 5 --lr 1.5e-4 --init-from "$BASE" --augment-preset rigid \
  --appearance-p 0.3
"${TRAIN[@]}" --out "$TUNED" --epochs 4 --lr 1.5e-4 --init-from "$RIGID" --augment-preset rigid \
  --appearance-p 0.5 --appearance-weights 3,1,1,1
silsim quantize --model "$TUNED" --data "$DATA"  # the calibration embeds through it, as the loop
python -m perception.evaluation.calibrate --model "$TUNED" --data "$DATA" --out "$PLAIN" --threads 2
silsim quantize --model "$PLAIN" --data "$DATA"
# read with the left-right mirror, refitted on it; the calibration above stays for the live loop
python -m perception.evaluation.calibrate --model "$PLAIN" --data "$DATA" --out "$CKPT" --threads 2 \
  --test-time-mirror on
silsim quantize --model "$CKPT" --data "$DATA"  # the int8 backbone the loop runs
silsim evaluate --data "$DATA" --model "$CKPT" --out "$RUN/eval" --perturb --perturb-frames 600 \
  --comparators all --ood-data "$OOD" --threads 1 --quiet
silsim evaluate --data "$DATA" --model "$CKPT" --out "$RUN/eval_unmirrored" --test-time-mirror off \
  --perturb --perturb-frames 600 --no-baselines --ood-data "$OOD" --threads 2 --quiet
silsim bench perception --model "$CKPT" --sizes 64,128 --frame-px 256 --backends torch,onnx,onnx-int8 \
  --json > "$RUN/bench.json"
python -m perception.evaluation.model_card --checkpoint "$CKPT" --metrics "$RUN/eval/metrics.json" \
  --bench "$RUN/bench.json" --notes perception/models/robot/NOTES.md \
  --commands perception/models/robot/reproduce.sh --out "$RUN/MODEL_CARD.md"
