#!/usr/bin/env bash
# Rebuilds the committed models and every report of docs/results/ from nothing:
# dataset generation, training, Tables I-IV (the default pipeline and the paper's) and the
# demo. About 22 hours on a 2-core x86-64 CPU, estimated from its parts (data 50 min,
# training 18.4 h: the VtM's five runs 7 h, the grid predictor's two runs 3 h, its 32-channel
# runs 3.4 h, the vertex predictor's six runs 5 h; Tables I-III 10 min, Table IV 0.8 h for the
# default pipeline and 45 min for the paper's, two manipulations at once, 1 h for the realtime
# one: 2.5 h of runs; the fabrics 5 min, the demo 1 min).
# Generation and training resume where they stopped, so a killed run continues with the same
# command. OUT (default: the repository) receives datasets/,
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
# more shapes for the VtM's fourth and fifth runs (the same flags, other seeds)
$R generate --sequences 1000 --seed 2 --jobs 2 --out "$D/extra"
$R generate --sequences 1000 --seed 3 --jobs 2 --out "$D/extra3"
# the vertex predictor's first runs were on the two-cell springs' data (models/README.md)
$R generate --bending springs --sequences 1000 --seed 1 --jobs 2 --out "$D/springs-main"
$R generate --sequences 50 --seed 202 --manipulations-per-sequence 1 --test-only --jobs 2 \
    --out "$D/test-main"
for m in tshirt sweater swimsuit; do
  $R generate --material "$m" --manipulations-per-sequence 1 --test-only --sequences 100 \
      --seed 101 --jobs 2 --out "$D/test-$m"
done

# models (models/README.md): each net from scratch into runs/, then runs started from the
# last one's weights (--init), the last into models/; --resume continues an interrupted run
resume() { [ -f "$1/checkpoint/state.json" ] && echo --resume || true; }
mkdir -p "$OUT/runs"
V=(--preset conv --workers 0 --hint-inputs --hint-lr-scale 10 --dataset "$D/main")
$R train vtm "${V[@]}" --out "$OUT/runs/vtm-run1" --epochs 90 $(resume "$OUT/runs/vtm-run1")
$R train vtm "${V[@]}" --out "$OUT/runs/vtm-run2" --init "$OUT/runs/vtm-run1" --epochs 75 --lr 3e-4 \
    --seed 2 $(resume "$OUT/runs/vtm-run2")
$R train vtm "${V[@]}" --out "$OUT/runs/vtm-run3" --init "$OUT/runs/vtm-run2" --epochs 90 --lr 3e-4 \
    --seed 3 $(resume "$OUT/runs/vtm-run3")
$R train vtm "${V[@]}" --extra-dataset "$D/extra" --out "$OUT/runs/vtm-run4" \
    --init "$OUT/runs/vtm-run3" --epochs 100 --lr 3e-4 --seed 4 $(resume "$OUT/runs/vtm-run4")
$R train vtm "${V[@]}" --extra-dataset "$D/extra" --extra-dataset "$D/extra3" --out "$M/vtm" \
    --init "$OUT/runs/vtm-run4" --epochs 90 --lr 3e-4 --seed 5 $(resume "$M/vtm")
for r in 1 2 3 4; do cp "$OUT/runs/vtm-run$r/log.csv" "$M/vtm/log_run$r.csv"; done
G=(--preset grid --loss-frames 8 --loss-vertices 256 --bucket 8 --patience 100 --dataset "$D/main"
   --schedule cosine --lr-min 1e-5)
$R train predictor "${G[@]}" --out "$OUT/runs/predictor-grid-run1" --epochs 55 --lr 1e-3 \
    $(resume "$OUT/runs/predictor-grid-run1")
$R train predictor "${G[@]}" --out "$M/predictor-grid" --init "$OUT/runs/predictor-grid-run1" \
    --epochs 70 --lr 3e-4 $(resume "$M/predictor-grid")
cp "$OUT/runs/predictor-grid-run1/train_log.csv" "$M/predictor-grid/train_log_run1.csv"
$R train predictor "${G[@]}" --map-channels 32 --out "$OUT/runs/predictor-grid32-run1" --epochs 45 \
    --lr 1e-3 $(resume "$OUT/runs/predictor-grid32-run1")
$R train predictor "${G[@]}" --map-channels 32 --out "$M/predictor-grid32" \
    --init "$OUT/runs/predictor-grid32-run1" --epochs 36 --lr 3e-4 --seed 2 $(resume "$M/predictor-grid32")
cp "$OUT/runs/predictor-grid32-run1/train_log.csv" "$M/predictor-grid32/train_log_run1.csv"
P=(--preset vertex --no-skip --loss-frames 8 --bucket 8 --patience 100)
C=(--epochs 20 --lr 3e-4 --schedule cosine --lr-min 1e-5)
if ! grep -q '^17,' "$OUT/runs/predictor-scratch/train_log.csv" 2>/dev/null; then
  $R train predictor "${P[@]}" --dataset "$D/springs-main" --out "$OUT/runs/predictor-scratch" \
      --epochs 12 $(resume "$OUT/runs/predictor-scratch")
  $R train predictor "${P[@]}" --dataset "$D/springs-main" --out "$OUT/runs/predictor-scratch" \
      --epochs 17 --lr 3e-4 --resume
fi
$R train predictor "${P[@]}" --dataset "$D/springs-main" --out "$OUT/runs/predictor-run2" \
    --init "$OUT/runs/predictor-scratch" "${C[@]}" $(resume "$OUT/runs/predictor-run2")
$R train predictor "${P[@]}" --dataset "$D/main" --out "$OUT/runs/predictor-run3" \
    --init "$OUT/runs/predictor-run2" "${C[@]}" $(resume "$OUT/runs/predictor-run3")
$R train predictor "${P[@]}" --dataset "$D/main" --out "$OUT/runs/predictor-run4" \
    --init "$OUT/runs/predictor-run3" --epochs 40 --lr 3e-4 --schedule cosine --lr-min 1e-5 \
    $(resume "$OUT/runs/predictor-run4")
$R train predictor "${P[@]}" --dataset "$D/main" --out "$OUT/runs/predictor-run5" \
    --init "$OUT/runs/predictor-run4" --loss-vertices 256 --epochs 30 --lr 3e-4 \
    --schedule cosine --lr-min 1e-5 $(resume "$OUT/runs/predictor-run5")
$R train predictor "${P[@]}" --dataset "$D/main" --out "$M/predictor" \
    --init "$OUT/runs/predictor-run5" --loss-vertices 256 --epochs 60 --lr 3e-4 \
    --schedule cosine --lr-min 1e-5 $(resume "$M/predictor")
cp "$OUT/runs/predictor-scratch/train_log.csv" "$M/predictor/train_log_from_scratch.csv"
cp "$OUT/runs/predictor-run2/train_log.csv" "$M/predictor/train_log_run2.csv"
cp "$OUT/runs/predictor-run3/train_log.csv" "$M/predictor/train_log_run3.csv"
cp "$OUT/runs/predictor-run4/train_log.csv" "$M/predictor/train_log_run4.csv"
cp "$OUT/runs/predictor-run5/train_log.csv" "$M/predictor/train_log_run5.csv"

# Tables I-II, III, IV (docs/results/README.md says what each shows)
$R eval estimation --model "$M/vtm" --dataset "$D/main" --every 5 \
    --materials "$D/test-tshirt" "$D/test-sweater" "$D/test-swimsuit" --out "$RES/estimation"
$R eval prediction --model "$M/predictor" --dataset "$D/main" --out "$RES/prediction"
# Table IV: the default pipeline, and the paper's (docs/results/README.md)
T=(--models "$M" --dataset "$D/test-main" --count 50 --scenarios none,slip,push)
$R eval correction "${T[@]}" --out "$RES/correction"
$R eval correction "${T[@]}" --pipeline paper --jobs 2 --out "$RES/correction-paper"
$R eval correction "${T[@]}" --realtime --check-cost 0.25 --correction-cost 0.24 \
    --out "$RES/correction-realtime"
# realtime on this machine's own measured times: run it alone, two runs on two cores
$R eval correction "${T[@]}" --realtime --jobs 2 --out "$RES/correction-realtime-measured"
# Fig. 9 in simulation: the towel's goals attempted on every fabric
$R eval fabrics --models "$M" --out "$RES/fabrics"
$R demo --models "$M" --out "$RES/demo"
