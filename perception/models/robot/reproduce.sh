#!/usr/bin/env bash
# Reproduces the shipped robot-view checkpoint, its evaluation and its model card from a clean
# checkout (about 9 h on a 2-core CPU: data ~25 + ~30 min, training ~254 + 40 + 33 + 55 min on
# one thread and 19 min on two, the OF-2 comparator and its control ~20-26 min side by side,
# calibration ~15 min, evaluation ~20-45 min). Two data sets: the one the earlier
# weights were trained on, recorded by the generator before the tissue's fine zone followed
# the pressing instrument (commit 7562987; its left-instrument sequences pressed near the
# shell's pinned border, see NOTES.md), and today's. On the first: the base run (three
# sessions: 17 epochs at lr 5e-4 without precise BN, 5 more at 1.5e-4, then on with precise BN
# until early stopping; `--resume` takes the same steps as an unbroken run), fine-tuned for 5
# epochs with the rigid augmentation and appearance randomisation on 30 % of the crops (best:
# epoch 2), again for 4 epochs with the nuisances on half the crops, haze drawn 3 times as often
# as each other kind (best: epoch 4). On today's: those weights fine-tuned for 3 epochs with the
# same options (best: epoch 2; the checkpoint shipped 2026-12-17, calibrated), then for 3 more
# at lr 5e-5 on two threads, alone (best: epoch 2; it ran from the calibrated 2026-12-17 file,
# whose weights are TUNED's: calibration leaves them as they are), then the calibrated
# uncertainty fitted on the int8 path with nuisance copies of the validation crops, once for
# reading each crop alone (the live loop; the out-of-distribution cut at the calibration half's
# conformal 95 % Mahalanobis distance) and once with its left-right mirror (at 98 %): each the
# first of 2, 3, 5 % false alarms whose gate withholds 90 % of the first bench set's errors
# above 0.5 N (NOTES.md).
set -euo pipefail
cd "$(dirname "$0")/../../.."
ROOT=$(pwd)
DATA_BEFORE=${DATA_BEFORE:-data/robot_specimen_before_fine_zone}
DATA=${DATA:-data/robot_specimen}
OOD=${OOD:-data/bench_ood}
RUN=${RUN:-runs/robot}
BASE="$RUN/effnetv2b0_robot_roi64_base.pt"
RIGID="$RUN/effnetv2b0_robot_roi64_rigid.pt"
BEFORE="$RUN/effnetv2b0_robot_roi64_before_fine_zone.pt"
TUNED="$RUN/effnetv2b0_robot_roi64_tuned.pt"
LONGER="$RUN/effnetv2b0_robot_roi64_longer.pt"
PLAIN="$RUN/effnetv2b0_robot_roi64_plain.pt"
CKPT="$RUN/effnetv2b0_robot_roi64.pt"
mkdir -p "$RUN"
git worktree add --detach "$RUN/generator_before_fine_zone" 7562987
(cd "$RUN/generator_before_fine_zone" && PYTHONPATH=. python -m teleop.cli dataset --scene robot \
  --out "$ROOT/$DATA_BEFORE" --sequences 96 --seed 0)
silsim dataset --scene robot --out "$DATA" --sequences 96 --seed 0
silsim dataset --out "$OOD" --sequences 3 --seed 7 --size 256
TRAIN=(silsim train --size 64 --roi-mm 16 --calibrate --threads 1)
"${TRAIN[@]}" --data "$DATA_BEFORE" --out "$BASE" --epochs 17 --precise-bn-batches 0
"${TRAIN[@]}" --data "$DATA_BEFORE" --out "$BASE" --epochs 22 --precise-bn-batches 0 --resume \
  --set-lr 1.5e-4
"${TRAIN[@]}" --data "$DATA_BEFORE" --out "$BASE" --epochs 40 --resume  # stops after 29 (best: 19)
"${TRAIN[@]}" --data "$DATA_BEFORE" --out "$RIGID" --epochs 5 --lr 1.5e-4 --init-from "$BASE" \
  --augment-preset rigid --appearance-p 0.3
"${TRAIN[@]}" --data "$DATA_BEFORE" --out "$BEFORE" --epochs 4 --lr 1.5e-4 --init-from "$RIGID" \
  --augment-preset rigid --appearance-p 0.5 --appearance-weights 3,1,1,1
"${TRAIN[@]}" --data "$DATA" --out "$TUNED" --epochs 3 --lr 1.5e-4 --init-from "$BEFORE" \
  --augment-preset rigid --appearance-p 0.5 --appearance-weights 3,1,1,1
silsim train --size 64 --roi-mm 16 --calibrate --threads 2 --data "$DATA" --out "$LONGER" \
  --epochs 3 --patience 3 --lr 5e-5 --init-from "$TUNED" --augment-preset rigid --appearance-p 0.5 \
  --appearance-weights 3,1,1,1
silsim quantize --model "$LONGER" --data "$DATA"  # the calibration embeds through it, as the loop
CAL=(python -m perception.evaluation.calibrate --data "$DATA" --threads 1 --nuisance-copies)
"${CAL[@]}" --model "$LONGER" --out "$PLAIN" --ood-false-alarm 0.05
silsim quantize --model "$PLAIN" --data "$DATA"
# read with the left-right mirror, refitted on it; the calibration above stays for the live loop
"${CAL[@]}" --model "$PLAIN" --out "$CKPT" --test-time-mirror on --ood-false-alarm 0.02
silsim quantize --model "$CKPT" --data "$DATA"  # the int8 backbone the loop runs
# the OF-2 comparator and its control: the shipped weights fine-tuned 2 more epochs with the
# same options, with and without the flow channel (side by side, one thread each)
OF2="$RUN/effnetv2b0_robot_roi64_of2.pt"
OF2_CONTROL="$RUN/effnetv2b0_robot_roi64_of2_control.pt"
ARMS=(--data "$DATA" --epochs 2 --lr 1.5e-4 --init-from "$CKPT" --augment-preset rigid
  --appearance-p 0.5 --appearance-weights 3,1,1,1)
"${TRAIN[@]}" "${ARMS[@]}" --out "$OF2" --flow-channel &
"${TRAIN[@]}" "${ARMS[@]}" --out "$OF2_CONTROL"
wait
silsim evaluate --data "$DATA" --model "$CKPT" --out "$RUN/eval" --perturb --perturb-frames 600 \
  --comparators all --of2-model "$OF2" --of2-control "$OF2_CONTROL" --ood-data "$OOD" --threads 1 --quiet
silsim evaluate --data "$DATA" --model "$CKPT" --out "$RUN/eval_unmirrored" --test-time-mirror off \
  --perturb --perturb-frames 600 --no-baselines --ood-data "$OOD" --threads 1 --quiet
silsim bench perception --model "$CKPT" --sizes 64,128 --frame-px 256 --backends torch,onnx,onnx-int8 \
  --json > "$RUN/bench.json"
python -m perception.evaluation.model_card --checkpoint "$CKPT" --metrics "$RUN/eval/metrics.json" \
  --bench "$RUN/bench.json" --notes perception/models/robot/NOTES.md \
  --commands perception/models/robot/reproduce.sh --out "$RUN/MODEL_CARD.md"
