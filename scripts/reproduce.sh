#!/usr/bin/env bash
# Rebuilds the committed compact models and every report of docs/results/ from nothing:
# dataset generation, training, Tables I-IV and the demo. About 9 hours on a 2-core CPU (estimated from its parts: training ≈ 1.2 h, Table IV ≈ 4.2 h before session 11, whose runs add ≈ 2.7 h).
# Each step resumes (generation, training) or is skipped when its output exists, so a killed
# run continues with the same command. OUT (default: the repository) receives datasets/,
# models/ and docs/results/.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${OUT:-.}"
R=build/refold
[ -x "$R" ] || scripts/build.sh

D="$OUT/datasets"
M="$OUT/models"
RES="$OUT/docs/results"
mkdir -p "$D" "$M" "$RES"

# data (paper §VII-B), plus Table I's three single-step material test sets and Table IV's
# 50 first-in-sequence test manipulations (the main set's test split has 27)
$R generate --sequences 1000 --seed 1 --jobs 2 --out "$D/main"
$R generate --sequences 50 --seed 202 --manipulations-per-sequence 1 --test-only --jobs 2 \
    --out "$D/test-main"
for m in tshirt sweater swimsuit; do
  $R generate --material "$m" --manipulations-per-sequence 1 --test-only --sequences 100 \
      --seed 101 --jobs 2 --out "$D/test-$m"
done

# models (models/README.md); --resume continues an interrupted run
resume() { [ -f "$1/checkpoint/state.json" ] && echo --resume || true; }
$R train vtm --preset compact --dataset "$D/main" --out "$M/vtm" --epochs 20 --workers 0 \
    $(resume "$M/vtm")
if ! grep -q '^30,' "$M/predictor/train_log.csv" 2>/dev/null; then
  P=(--preset compact --dataset "$D/main" --out "$M/predictor" --loss-frames 8 --cumulative --canonical
     --reconstruction-weight 1)
  $R train predictor "${P[@]}" --epochs 13 $(resume "$M/predictor")
  $R train predictor "${P[@]}" --epochs 30 --lr 3e-4 --resume
fi

# Tables I-II, III, IV (docs/results/README.md says what each shows)
$R eval estimation --model "$M/vtm" --dataset "$D/main" --every 5 \
    --materials "$D/test-tshirt" "$D/test-sweater" "$D/test-swimsuit" --out "$RES/estimation"
$R eval prediction --model "$M/predictor" --dataset "$D/main" --out "$RES/prediction"
# the reports of sessions 5-7 compared outcomes with goals in the world frame with a 1.5 degree
# start perturbation (the defaults are now the cloth frame and 2.5 degrees, docs/conventions.md)
W=(--goal-frame world --perturb-rotation 1.5)
# the reports of sessions 5-6 were made at the slip friction of that time, 0.05
# (docs/conventions.md); the default is now the paper's severity, 0.175
OLD=(--slip-friction 0.05 "${W[@]}")
T=(--models "$M" --dataset "$D/test-main" --count 50 --optimizer cem "${OLD[@]}")
$R eval correction "${T[@]}" --out "$RES/correction-cem-50"
$R eval correction "${T[@]}" --reference --audit --out "$RES/correction-cem-reference-50"
$R eval correction "${T[@]}" --reference --realtime --out "$RES/correction-cem-reference-realtime-50"
$R eval correction --models "$M" --dataset "$D/test-main" --count 10 --optimizer cem --calibrate "${OLD[@]}" \
    --out "$RES/correction-cem-calibrated-10"
$R eval correction --models "$M" --dataset "$D/test-main" --count 10 --optimizer adam --reference "${OLD[@]}" \
    --audit --out "$RES/correction-adam-reference-10"
$R eval correction --models "$M" --dataset "$D/test-main" --count 10 --planner sim --audit "${OLD[@]}" \
    --out "$RES/correction-sim-10"
S=(--models "$M" --dataset "$D/test-main" --planner sim --identify-friction "${OLD[@]}")
$R eval correction "${S[@]}" --count 50 --audit --out "$RES/correction-sim-identify-50"
$R eval correction "${S[@]}" --count 10 --threshold 0.001 --audit \
    --out "$RES/correction-sim-identify-t001-10"
$R eval correction "${S[@]}" --count 10 --realtime --out "$RES/correction-sim-identify-realtime-10"
$R eval correction --models "$M" --dataset "$D/test-main" --planner sim --identify-friction \
    --count 50 --scenarios slip --audit "${W[@]}" --out "$RES/correction-sim-identify-slip0175-50"
$R eval correction --models "$M" --dataset "$D/test-main" --count 10 --planner sim --reference "${OLD[@]}" \
    --audit --out "$RES/correction-sim-reference-10"
# session 7: the default slip (0.175); the oracle (diagnostic)
N=(--models "$M" --dataset "$D/test-main" --count 50 --planner sim --identify-friction "${W[@]}")
$R eval correction "${N[@]}" --realtime --out "$RES/correction-sim-identify-realtime-50"
$R eval correction "${N[@]}" --mid-course --scenarios push --out "$RES/correction-sim-midcourse-push-50"
$R eval correction --models "$M" --dataset "$D/test-main" --count 10 --planner sim --oracle \
    --scenarios push "${W[@]}" --out "$RES/correction-sim-oracle-push-10"
# session 8: the cloth goal frame and the 2.5 degree start perturbation (the defaults); the
# uncorrected runs that matched the perturbation and rechecked the slip friction
C=(--models "$M" --dataset "$D/test-main" --count 50 --correct off)
$R eval correction "${C[@]}" --perturb-rotation 1.5 --out "$RES/calibration/uncorrected-rot1.5"
for r in 2.3 2.4 2.5 3.5; do
  $R eval correction "${C[@]}" --scenarios none --perturb-rotation $r \
      --out "$RES/calibration/uncorrected-none-rot$r"
done
$R eval correction "${C[@]}" --scenarios slip,push --out "$RES/calibration/uncorrected-slip-push-rot2.5"
$R eval correction "${C[@]}" --scenarios slip --slip-friction 0.2 \
    --out "$RES/calibration/uncorrected-slip0.2-rot2.5"
G=(--models "$M" --dataset "$D/test-main" --planner sim --identify-friction)
# the rgbd-model reports before session 18 took every fit to the points (ratio 1; the default
# is now 0.6, docs/correction.md)
F1=(--fit-accept-ratio 1)
$R eval correction "${G[@]}" --count 50 --scenarios none,push \
    --out "$RES/correction-sim-identify-cloth-none-push-50"
$R eval correction "${G[@]}" --count 50 --scenarios slip --out "$RES/correction-sim-identify-cloth-slip-50"
$R eval correction "${G[@]}" --count 10 --realtime --out "$RES/correction-sim-identify-cloth-realtime-10"
$R eval correction "${G[@]}" --count 10 --scenarios slip,push --time-limit 1 \
    --out "$RES/correction-sim-identify-cloth-tl1-10"
# session 9: not repeating stalled searches (an option: it raised every error)
for sc in none,push slip; do
  $R eval correction "${G[@]}" --count 50 --scenarios $sc --skip-stalled \
      --out "$RES/correction-sim-identify-cloth-skip-stalled-${sc/,/-}-50"
done
# session 10: one Gauss-Newton step per correction (an option), and realtime runs whose delay
# counts the whole check (estimate, prediction, correction)
for sc in none,push slip; do
  $R eval correction "${G[@]}" --count 50 --scenarios $sc --one-step \
      --out "$RES/correction-sim-identify-cloth-one-step-${sc/,/-}-50"
done
$R eval correction "${G[@]}" --count 10 --realtime --one-step \
    --out "$RES/correction-sim-identify-cloth-one-step-realtime-10"
# session 11: the trigger at MSE 0.001 with one step per correction (every Table IV target),
# its realtime run, and the same through the RGBD path fitted by the robot's simulator
for sc in none,push slip; do
  $R eval correction "${G[@]}" --count 50 --scenarios $sc --one-step --threshold 0.001 \
      --out "$RES/correction-sim-identify-cloth-one-step-t001-${sc/,/-}-50"
done
$R eval correction "${G[@]}" --count 10 --realtime --one-step --threshold 0.001 \
    --out "$RES/correction-sim-identify-cloth-one-step-t001-realtime-10"
$R eval correction "${G[@]}" --count 10 --one-step --threshold 0.001 --estimate rgbd-model "${F1[@]}" \
    --out "$RES/correction-sim-identify-cloth-one-step-t001-rgbd-model-10"
# session 12: realtime, the robot waiting for its frame-0 check (and preparing the Jacobian
# there), on 50; the same realtime run through the RGBD path fitted by the robot's simulator
# (since session 12 the session-11 realtime line above measures this behaviour too; since
# session 13 every realtime line measures one check at a time, and the frame-0 preparation
# reaches the planner: session 12's reports were made without either; since session 14 the
# first correction recomputes that Jacobian when the identified friction differs; since
# session 15 Prepare computes one on every friction candidate and candidates far off are ruled
# out, and the 50-manipulation reports below were remade with it, none and push in reports of
# their own, each on one core beside the other)
for sc in none push slip; do
  $R eval correction "${G[@]}" --count 50 --scenarios $sc --realtime --one-step --threshold 0.001 \
      --out "$RES/correction-sim-identify-cloth-one-step-t001-realtime-$sc-50"
done
$R eval correction "${G[@]}" --count 10 --realtime --one-step --threshold 0.001 --rollout-threads 2 \
    --out "$RES/correction-sim-identify-cloth-one-step-t001-realtime-threads2-10"
# a robot with two cores (session 16; alone on the machine)
$R eval correction "${G[@]}" --count 50 --scenarios push --realtime --one-step --threshold 0.001 \
    --rollout-threads 2 --out "$RES/correction-sim-identify-cloth-one-step-t001-realtime-threads2-push-50"
for sc in none,push slip; do
  $R eval correction "${G[@]}" --count 10 --scenarios $sc --realtime --one-step --threshold 0.001 \
      --estimate rgbd-model "${F1[@]}" --out "$RES/correction-sim-identify-cloth-one-step-t001-rgbd-model-realtime-${sc/,/-}-10"
  # the same at the paper's trigger (session 16): the RGBD estimate's error is near 0.001
  $R eval correction "${G[@]}" --count 10 --scenarios $sc --realtime --one-step --threshold 0.003 \
      --estimate rgbd-model "${F1[@]}" --out "$RES/correction-sim-identify-cloth-one-step-t003-rgbd-model-realtime-${sc/,/-}-10"
done
# session 17: the learned predictor at the current defaults (CEM with --reference, the best
# learned configuration); the RGBD path on 50, not realtime, at both triggers
$R eval correction --models "$M" --dataset "$D/test-main" --count 50 --optimizer cem --reference \
    --out "$RES/correction-cem-reference-cloth-50"
for t in 001 003; do
  $R eval correction "${G[@]}" --count 50 --one-step --threshold 0.$t --estimate rgbd-model "${F1[@]}" \
      --out "$RES/correction-sim-identify-cloth-one-step-t$t-rgbd-model-50"
done
# session 18: the RGBD path taking a fit only when it explains the points clearly better than
# the twin (the default ratio 0.6), on test-main and on a second set of 50 (seed 303)
$R eval correction "${G[@]}" --count 50 --one-step --threshold 0.001 --estimate rgbd-model \
    --out "$RES/correction-sim-identify-cloth-one-step-t001-rgbd-model-fit06-50"
$R eval correction "${G[@]}" --count 50 --one-step --threshold 0.003 --estimate rgbd-model --correct on \
    --out "$RES/correction-sim-identify-cloth-one-step-t003-rgbd-model-fit06-50"
for sc in none,push slip; do
  $R eval correction "${G[@]}" --count 10 --scenarios $sc --realtime --one-step --threshold 0.001 \
      --estimate rgbd-model --out "$RES/correction-sim-identify-cloth-one-step-t001-rgbd-model-fit06-realtime-${sc/,/-}-10"
done
$R generate --sequences 50 --seed 303 --manipulations-per-sequence 1 --test-only --jobs 2 \
    --out "$D/val-303"
$R eval correction --models "$M" --dataset "$D/val-303" --planner sim --identify-friction --count 50 \
    --one-step --threshold 0.001 --estimate rgbd-model --out "$RES/correction-val303-rgbd-model-fit06-50"
$R eval correction --models "$M" --dataset "$D/val-303" --planner sim --identify-friction --count 50 \
    --one-step --threshold 0.001 --estimate rgbd-model "${F1[@]}" --correct on \
    --out "$RES/correction-val303-rgbd-model-fit1-50"
$R demo --models "$M" --out "$RES/demo"
