#!/usr/bin/env bash
# CLI tests of `refold train predictor`, `refold predict`, `refold eval prediction` and
# `refold bench predict` on a tiny generated dataset and a tiny net, and the bad-input errors
# (exit 2, one line on stderr naming the problem).
source "$(dirname "$0")/lib.sh"

"$refold" generate --sequences 3 --out "$tmp/ds" --seed 5 --manipulations-per-sequence 1 \
  --speed 0.6 --substeps 4 --sequences-per-part 1 >/dev/null 2>"$tmp/gen.err" \
  && pass "tiny dataset" || { fail "tiny dataset ($(cat "$tmp/gen.err"))"; echo "$fails failed"; exit 1; }

"$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/model" --epochs 1 \
  --batch 2 --max-frames 20 >"$tmp/train.out" 2>"$tmp/train.err" \
  && pass "train predictor" || fail "train predictor ($(cat "$tmp/train.err"))"
[ -f "$tmp/model/model.pt" ] && [ -f "$tmp/model/model.json" ] && [ -f "$tmp/model/train_log.csv" ] \
  && [ -f "$tmp/model/checkpoint/state.json" ] && pass "model folder layout" || fail "model folder layout"
grep -q "epoch 1" "$tmp/train.err" && pass "train progress" || fail "train progress ($(cat "$tmp/train.err"))"
"$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/model" --epochs 2 \
  --batch 2 --max-frames 20 --resume >"$tmp/resume.out" 2>&1 \
  && grep -q "after 2 epochs" "$tmp/resume.out" && [ "$(wc -l <"$tmp/model/train_log.csv")" -eq 3 ] \
  && pass "train --resume" || fail "train --resume ($(cat "$tmp/resume.out"))"
# SIGKILL at a random moment after the first checkpoint, then --resume: the weights (bytes) and
# the logged losses (epoch .. best_val_loss, not the timings) of an uninterrupted run
kill_and_resume "$tmp/whole" "$tmp/killed" "$refold" train predictor --preset tiny --dataset "$tmp/ds" \
  --epochs 4 --batch 2 --max-frames 20 --patience 100 --steps-per-epoch 150
cmp -s "$tmp/whole/model.pt" "$tmp/killed/model.pt" \
  && [ "$(wc -l <"$tmp/whole/train_log.csv")" -eq 5 ] \
  && [ "$(cut -d, -f1-5 "$tmp/whole/train_log.csv")" = "$(cut -d, -f1-5 "$tmp/killed/train_log.csv")" ] \
  && pass "train predictor killed ($killed) and resumed equals an uninterrupted run" \
  || fail "train predictor killed ($killed) and resumed equals an uninterrupted run"
# --init: with a step too small to move them, the weights of $tmp/whole validate as they did there
"$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/init" --init "$tmp/whole" \
  --epochs 1 --batch 2 --max-frames 20 --steps-per-epoch 1 --lr 1e-12 --lr-min 0 >/dev/null 2>&1
python3 -c "
import csv, sys
best = float(list(csv.DictReader(open('$tmp/whole/train_log.csv')))[-1]['best_val_loss'])
init = float(list(csv.DictReader(open('$tmp/init/train_log.csv')))[-1]['val_loss'])
sys.exit(0 if abs(init - best) < 1e-6 * best else 1)" \
  && pass "train predictor --init starts from the model's weights" \
  || fail "train predictor --init starts from the model's weights"
# --schedule cosine: the logged rate (each epoch's last step's) follows
# lr_min + (lr - lr_min) (1 + cos(pi step / (steps - 1))) / 2 over the 6 steps of --epochs 2
"$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/cosine" --epochs 2 --batch 2 \
  --max-frames 20 --steps-per-epoch 3 --patience 100 --schedule cosine --lr 1e-3 --lr-min 1e-5 \
  >/dev/null 2>&1
python3 -c "
import csv, math, sys
lrs = [float(r['lr']) for r in csv.DictReader(open('$tmp/cosine/train_log.csv'))]
want = [1e-5 + (1e-3 - 1e-5) * (1 + math.cos(math.pi * s / 5)) / 2 for s in (2, 5)]
sys.exit(0 if len(lrs) == 2 and all(abs(a - b) < 1e-9 for a, b in zip(lrs, want)) else 1)" \
  && pass "train predictor --schedule cosine" || fail "train predictor --schedule cosine"
expect_error "train predictor --init of another config" "is not the one being trained" \
  "$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/init-other" \
  --init "$tmp/whole" --residual --epochs 1
[ ! -e "$tmp/init-other" ] && pass "a refused --init writes nothing" || fail "a refused --init writes nothing"
expect_error "train predictor --lr-min above --lr" "--lr-min must be in" \
  "$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/lrmin" --lr 1e-4 --lr-min 1e-3
"$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/model_flags" --epochs 1 \
  --batch 2 --max-frames 20 --canonical --cumulative --residual >/dev/null 2>"$tmp/flags.err" \
  && grep -q '"canonical_heading": true' "$tmp/model_flags/model.json" \
  && grep -q '"cumulative_input": true' "$tmp/model_flags/model.json" \
  && grep -q '"residual": true' "$tmp/model_flags/model.json" \
  && pass "train --canonical --cumulative --residual records them" \
  || fail "train --canonical --cumulative --residual ($(cat "$tmp/flags.err"))"
"$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/model_recon" --epochs 1 \
  --batch 2 --max-frames 20 --reconstruction-weight 0.5 >/dev/null 2>"$tmp/recon.err" \
  && grep -q '"reconstruction_weight": 0.5' "$tmp/model_recon/model.json" \
  && pass "train --reconstruction-weight records it" \
  || fail "train --reconstruction-weight ($(cat "$tmp/recon.err"))"
"$refold" train predictor --preset vertex --dataset "$tmp/ds" --out "$tmp/model_vertex" --epochs 1 \
  --batch 2 --max-frames 20 --bucket 2 --loss-frames 2 --latent 8 --vertex-hidden 8 \
  --map-channels 4 --map-size 4 >/dev/null 2>"$tmp/vertex.err" \
  && grep -q '"decoder": "vertex"' "$tmp/model_vertex/model.json" \
  && grep -q '"bucket": 2' "$tmp/model_vertex/model.json" \
  && pass "train --preset vertex --bucket records them" \
  || fail "train --preset vertex ($(cat "$tmp/vertex.err"))"
"$refold" train predictor --preset vertex --dataset "$tmp/ds" --out "$tmp/profile" \
  --batch 2 --max-frames 20 --loss-frames 2 --latent 8 --vertex-hidden 8 --profile-steps 3 \
  >"$tmp/profile.out" 2>"$tmp/profile.err" && python3 - "$tmp/profile/profile.json" <<'PY' \
  && [ ! -e "$tmp/profile/checkpoint" ] && pass "train --profile-steps" \
  || fail "train --profile-steps ($(cat "$tmp/profile.err"))"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["steps"] == 3, j
t = j["seconds_per_step"]
for k in ("batch", "encoder", "lstm", "decoder", "backward", "update", "total"):
    assert t[k] >= 0, (k, t)
assert 0 <= j["lstm_padded_fraction"] < 1, j
PY
expect_error "reconstruction loss on a vertex net" "needs direct decoding" \
  "$refold" train predictor --preset vertex --dataset "$tmp/ds" --out "$tmp/m4" \
  --reconstruction-weight 1
expect_error "a bad vertex-decoder size" "--map-size must be in" \
  "$refold" train predictor --preset vertex --dataset "$tmp/ds" --out "$tmp/m4" --map-size 40
expect_error "train into a used folder without --resume" "pass --resume" \
  "$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/model" --epochs 1
expect_error "reconstruction loss on a residual net" "needs direct decoding" \
  "$refold" train predictor --preset tiny --dataset "$tmp/ds" --out "$tmp/m3" --residual \
  --reconstruction-weight 1
expect_error "train on a missing dataset" "not a dataset directory" \
  "$refold" train predictor --dataset "$tmp/nope" --out "$tmp/m2"

# a flat start mesh and a half fold's motions from `refold manip --json`
"$refold" manip --manipulation "-1 -1 -1 1 1.4 0" --json >"$tmp/motions.json" \
  && pass "manip --json motions" || fail "manip --json motions"
python3 - "$tmp" <<'PY'
import struct, sys
t = sys.argv[1]
# a flat 32x32 grid as ASCII PLY (world frame, meters)
with open(t + "/flat.ply", "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 1024\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n")
    for i in range(32):
        for j in range(32):
            f.write("%f %f 0\n" % (0.12 * (-1 + 2 * i / 31), 0.12 * (-1 + 2 * j / 31)))
import json
m = json.load(open(t + "/motions.json"))["motions"]
json.dump({"motions": [r[:5] for r in m]}, open(t + "/narrow.json", "w"))
bad = [list(r) for r in m]; bad[3][1] = None
json.dump({"motions": bad}, open(t + "/nan.json", "w"))
PY
"$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/model" --out "$tmp/pred" >"$tmp/pred.out" 2>&1 \
  && [ -s "$tmp/pred/final.ply" ] && [ -s "$tmp/pred/final.png" ] \
  && pass "predict" || fail "predict ($(cat "$tmp/pred.out"))"
"$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/model" --out "$tmp/pred_all" --all-frames >/dev/null 2>&1 \
  && [ "$(ls "$tmp/pred_all" | grep -c '^frame_')" -eq "$(python3 -c "import json;print(len(json.load(open('$tmp/motions.json'))['motions']))")" ] \
  && cmp -s "$tmp/pred/final.ply" "$tmp/pred_all/final.ply" \
  && pass "predict --all-frames" || fail "predict --all-frames"
"$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/model_flags" --out "$tmp/pred_flags" >"$tmp/pred_flags.out" 2>&1 \
  && [ -s "$tmp/pred_flags/final.ply" ] \
  && pass "predict with a canonical + cumulative + residual model" \
  || fail "predict with the flags model ($(cat "$tmp/pred_flags.out"))"
"$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/model_vertex" --out "$tmp/pred_vertex" >"$tmp/pred_vertex.out" 2>&1 \
  && [ -s "$tmp/pred_vertex/final.ply" ] && pass "predict with a vertex model" \
  || fail "predict with a vertex model ($(cat "$tmp/pred_vertex.out"))"

expect_error "motions of the wrong width" "expected 6" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/narrow.json" \
  --model "$tmp/model" --out "$tmp/p2"
expect_error "NaN motions" "non-finite" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/nan.json" \
  --model "$tmp/model" --out "$tmp/p2"
expect_error "grasp outside the cloth" "outside the cloth" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1.5 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/model" --out "$tmp/p2"
expect_error "motions for a hand that holds nothing" "holds nothing" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 nan nan" --motions "$tmp/motions.json" \
  --model "$tmp/model" --out "$tmp/p2"
mkdir -p "$tmp/foreign" && echo "hello" >"$tmp/foreign/model.pt" && echo '{"a": 1}' >"$tmp/foreign/model.json"
expect_error "foreign model" "not a refold model" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/foreign" --out "$tmp/p2"
cp -r "$tmp/model" "$tmp/corrupt" && head -c 1000 "$tmp/model/model.pt" >"$tmp/corrupt/model.pt"
expect_error "truncated model" "truncated" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/corrupt" --out "$tmp/p2"
expect_error "missing model" "no such directory" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 -1 1" --motions "$tmp/motions.json" \
  --model "$tmp/none" --out "$tmp/p2"
[ ! -e "$tmp/p2/final.ply" ] && pass "nothing written on errors" || fail "nothing written on errors"

"$refold" eval prediction --model "$tmp/model" --dataset "$tmp/ds" --out "$tmp/report" \
  >"$tmp/eval.out" 2>&1 && python3 - "$tmp/report.json" <<'PY' \
  && [ -s "$tmp/report.md" ] && [ -s "$tmp/report_along.png" ] \
  && pass "eval prediction" || fail "eval prediction ($(cat "$tmp/eval.out"))"
import json, sys
j = json.load(open(sys.argv[1]))
for h in ("50", "100", "200"):
    r = j["table3"][h]
    assert r["test"] > 0 and r["train"] > 0 and r["time_ms"] > 0, r
    assert r["test_nothing_moves"] > 0, r
    assert r["test_kinematic"] > 0, r
assert j["rotation"]["rotated"] > 0
PY

"$refold" eval prediction-curve --run "$tmp/model" --run "$tmp/model_vertex" --out "$tmp/curve.png" \
  >"$tmp/curve.out" 2>&1 && [ -s "$tmp/curve.png" ] && grep -q "2 curves" "$tmp/curve.out" \
  && pass "eval prediction-curve" || fail "eval prediction-curve ($(cat "$tmp/curve.out"))"
expect_error "learning curve of a folder without a log" "no train_log.csv" \
  "$refold" eval prediction-curve --run "$tmp/none" --out "$tmp/c2.png"

"$refold" bench predict --help | grep -q -- "--json" && pass "bench predict --help" \
  || fail "bench predict --help"
"$refold" bench predict --preset compact --reps 1 --model "$tmp/model" --json | python3 -c "
import json, sys
r = json.load(sys.stdin)['results']
assert {x['preset'] for x in r} == {'compact', 'model:tiny'}, r
assert all(x['median_ms'] > 0 for x in r)" && pass "bench predict --model" || fail "bench predict --model"

if [ $fails -eq 0 ]; then echo "all passed"; else echo "$fails failed"; exit 1; fi
