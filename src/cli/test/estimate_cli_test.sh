#!/usr/bin/env bash
# CLI tests of `refold estimate`, `refold train vtm`, `refold eval estimation` and
# `refold bench estimate`: bad input exits 2 with one clear line; a tiny dataset and a tiny
# model run end to end. $1: the refold binary.
source "$(dirname "$0")/lib.sh"
# stderr may end in blank lines here: count only the lines with text
stderr_lines() { grep -vc '^\s*$' "$tmp/err"; }

for sub in estimate "train vtm" "eval estimation" "bench estimate"; do
  $refold $sub --help >/dev/null && pass "$sub --help" || fail "$sub --help"
done

# a flat cloth as a point cloud, an empty cloud and an all-NaN cloud
python3 - "$tmp" <<'PY'
import sys
d = sys.argv[1]
def ply(path, pts):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\nproperty float z\nend_header\n" % len(pts))
        for p in pts: f.write("%s %s %s\n" % p)
ply(d + "/flat.ply", [(0.12 * (-1 + 2 * i / 31), 0.12 * (-1 + 2 * j / 31), 0.001) for i in range(32) for j in range(32)])
ply(d + "/empty.ply", [])
ply(d + "/nan.ply", [("nan", "nan", "nan")] * 10)
PY

# model folder errors
expect_error "estimate missing model" "no such directory" "$refold" estimate --points "$tmp/flat.ply" --model "$tmp/none" --out "$tmp/m.ply"
mkdir -p "$tmp/foreign"; echo "hello" >"$tmp/foreign/model.pt"; echo '{"format": "other"}' >"$tmp/foreign/model.json"
expect_error "estimate foreign model" "not a refold model" "$refold" estimate --points "$tmp/flat.ply" --model "$tmp/foreign" --out "$tmp/m.ply"

# a tiny dataset and a tiny model (seconds)
if "$refold" generate --sequences 3 --manipulations-per-sequence 1 --seed 5 --out "$tmp/ds" >"$tmp/gen.log" 2>&1; then
  pass "generate a tiny dataset"
  if "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/tiny" --epochs 2 --stop-after 1 \
      --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet >"$tmp/train.log" 2>&1; then
    pass "train vtm tiny"
  else
    fail "train vtm tiny ($(tail -2 "$tmp/train.log"))"
  fi
  [ -s "$tmp/tiny/model.pt" ] && [ -s "$tmp/tiny/log.csv" ] && pass "model folder and log written" || fail "model folder and log written"
  # an extra dataset made the same way trains beside the main one; one made otherwise is refused
  "$refold" generate --sequences 3 --manipulations-per-sequence 1 --seed 6 --out "$tmp/ds-extra" >/dev/null 2>&1
  "$refold" generate --sequences 3 --manipulations-per-sequence 1 --seed 6 --material tshirt \
      --out "$tmp/ds-tshirt" >/dev/null 2>&1
  if "$refold" train vtm --preset tiny --dataset "$tmp/ds" --extra-dataset "$tmp/ds-extra" \
      --out "$tmp/tiny-extra" --epochs 1 --samples-per-epoch 16 --val-samples 8 --batch 8 \
      >"$tmp/extra.log" 2>&1 && grep -q "(.* of $tmp/ds)" "$tmp/extra.log" \
      && grep -q '"dataset_id": "ds + ds-extra"' "$tmp/tiny-extra/model.json"; then
    pass "train vtm --extra-dataset trains on both and records both"
  else
    fail "train vtm --extra-dataset ($(tail -2 "$tmp/extra.log"))"
  fi
  expect_error "train vtm --extra-dataset of another cloth" 'its meta.json "material" differs' \
    "$refold" train vtm --preset tiny --dataset "$tmp/ds" --extra-dataset "$tmp/ds-tshirt" \
    --out "$tmp/tiny-tshirt" --epochs 1 --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet
  expect_error "train vtm rotation out of range" "--rotation-max-deg must be in" "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/rot" --epochs 1 --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet --rotation-max-deg 200
  expect_error "train without --resume over a checkpoint" "resume" "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/tiny" --epochs 2 --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet
  expect_error "a cosine run resumed to another length" "other options" "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/tiny" --epochs 3 --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet --resume
  "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/tiny" --epochs 2 --samples-per-epoch 16 \
      --val-samples 8 --batch 8 --quiet --resume >/dev/null 2>&1 && [ "$(wc -l <"$tmp/tiny/log.csv")" -eq 3 ] \
      && pass "train vtm --resume runs the rest" || fail "train vtm --resume runs the rest"
  "$refold" train vtm --preset tiny --hidden 12,8 --dataset "$tmp/ds" --out "$tmp/custom" --epochs 1 \
      --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet >/dev/null 2>&1 \
      && python3 -c "
import json, sys; c = json.load(open('$tmp/custom/model.json'))['config']
sys.exit(0 if c['hidden'] == [12, 8] and c['preset'] == 'custom' else 1)" \
      && pass "train vtm --hidden sets the widths" || fail "train vtm --hidden sets the widths"
  expect_error "train vtm --hidden 0" "--hidden" "$refold" train vtm --hidden 0,8 --dataset "$tmp/ds" --out "$tmp/custom0"
  "$refold" train vtm --preset conv --conv-channels 4,8 --hidden 12 --hint-inputs --dataset "$tmp/ds" \
      --out "$tmp/conv" --epochs 1 --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet >/dev/null 2>&1 \
      && python3 -c "
import json, sys; c = json.load(open('$tmp/conv/model.json'))['config']
sys.exit(0 if c['encoder'] == 'conv' and c['conv_channels'] == [4, 8] else 1)" \
      && "$refold" estimate --model "$tmp/conv" --points "$tmp/flat.ply" --out "$tmp/conv.ply" >/dev/null 2>&1 \
      && pass "train vtm --preset conv trains a conv encoder that estimates" \
      || fail "train vtm --preset conv trains a conv encoder that estimates"
  expect_error "train vtm --conv-channels without the conv preset" "--conv-channels needs --preset conv" \
    "$refold" train vtm --preset tiny --conv-channels 4 --dataset "$tmp/ds" --out "$tmp/conv0"
  # SIGKILL at a random moment after the first checkpoint, then --resume: the weights (bytes)
  # and the log's numbers (epoch .. val_mu_error, not its timings) of an uninterrupted run
  kill_and_resume "$tmp/whole" "$tmp/killed" "$refold" train vtm --preset tiny --dataset "$tmp/ds" \
    --epochs 3 --samples-per-epoch 512 --val-samples 8 --batch 8 --workers 0 --quiet
  cmp -s "$tmp/whole/model.pt" "$tmp/killed/model.pt" \
    && [ "$(cut -d, -f1-7 "$tmp/whole/log.csv")" = "$(cut -d, -f1-7 "$tmp/killed/log.csv")" ] \
    && pass "train vtm killed (${killed}) and resumed equals an uninterrupted run" \
    || fail "train vtm killed (${killed}) and resumed equals an uninterrupted run"
  # killed after an epoch's log row but before its checkpoint: the resumed run logs it once
  "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/torn" --epochs 3 --stop-after 2 \
      --samples-per-epoch 512 --val-samples 8 --batch 8 --workers 0 --quiet >/dev/null 2>&1
  tail -1 "$tmp/torn/log.csv" | sed 's/^2,/3,/' >>"$tmp/torn/log.csv"
  "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/torn" --epochs 3 \
      --samples-per-epoch 512 --val-samples 8 --batch 8 --workers 0 --quiet --resume >/dev/null 2>&1
  [ "$(cut -d, -f1-7 "$tmp/whole/log.csv")" = "$(cut -d, -f1-7 "$tmp/torn/log.csv")" ] \
    && pass "a resumed run's log keeps only its checkpoint's epochs" \
    || fail "a resumed run's log keeps only its checkpoint's epochs"
  # --init: with a step too small to move them, the weights of $tmp/whole validate as they did
  # there (to the float16 storage), unlike the same run from a random init
  for init in init random; do
    "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/$init" --epochs 1 --lr 1e-12 \
        --lr-min 0 --samples-per-epoch 8 --val-samples 8 --batch 8 --workers 0 --quiet \
        $([ $init = init ] && echo --init "$tmp/whole") >/dev/null 2>&1
  done
  python3 -c "
import csv, sys
rows = lambda p: list(csv.DictReader(open(p)))
trained = min(float(r['val_mu_error']) for r in rows('$tmp/whole/log.csv'))  # the saved epoch's
init = float(rows('$tmp/init/log.csv')[-1]['val_mu_error'])
random = float(rows('$tmp/random/log.csv')[-1]['val_mu_error'])
sys.exit(0 if abs(init - trained) < 0.01 * trained and abs(random - trained) > 0.05 * trained else 1)" \
      && grep -q '"init_from"' "$tmp/init/model.json" \
      && pass "train vtm --init starts from the model's weights" \
      || fail "train vtm --init starts from the model's weights"
  expect_error "train vtm --init of another net" "is not the one being trained" "$refold" train vtm \
      --preset tiny --dataset "$tmp/ds" --out "$tmp/init-other" --init "$tmp/custom" --epochs 1 --quiet
  [ ! -e "$tmp/init-other" ] && pass "a refused --init writes nothing" || fail "a refused --init writes nothing"
  "$refold" train vtm --preset tiny --dataset "$tmp/ds" --out "$tmp/paper-recipe" --paper-recipe --epochs 1 \
      --samples-per-epoch 16 --val-samples 8 --batch 8 --quiet >/dev/null 2>&1 \
      && grep -q '"optimizer": "signsgd"' "$tmp/paper-recipe/model.json" \
      && grep -q '"canonical_heading": false' "$tmp/paper-recipe/model.json" \
      && pass "train vtm --paper-recipe" || fail "train vtm --paper-recipe"

  "$refold" estimate --points "$tmp/flat.ply" --model "$tmp/tiny" --out "$tmp/est.ply" --mu "$tmp/mu.ply" \
      --sigma "$tmp/sigma.npy" --png "$tmp/est.png" --json >"$tmp/est.json" && [ -s "$tmp/est.ply" ] \
      && [ -s "$tmp/mu.ply" ] && [ -s "$tmp/sigma.npy" ] && [ -s "$tmp/est.png" ] \
      && pass "estimate from points" || fail "estimate from points"
  python3 -c "
import json,sys; j=json.load(open('$tmp/est.json')); assert j['occupied_voxels']>0 and j['refine']['iterations']>=0
assert j['sigma_mean_m2']>0" && pass "estimate json" || fail "estimate json"
  expect_error "estimate empty cloud" "empty" "$refold" estimate --points "$tmp/empty.ply" --model "$tmp/tiny" --out "$tmp/m.ply"
  expect_error "estimate NaN cloud" "not finite" "$refold" estimate --points "$tmp/nan.ply" --model "$tmp/tiny" --out "$tmp/m.ply"
  expect_error "estimate two inputs" "error" "$refold" estimate --points "$tmp/flat.ply" --voxels "$tmp/v.npy" --model "$tmp/tiny" --out "$tmp/m.ply"

  # broken copies of the model
  cp -r "$tmp/tiny" "$tmp/trunc"; head -c 1000 "$tmp/tiny/model.pt" >"$tmp/trunc/model.pt"
  expect_error "estimate truncated model" "truncated" "$refold" estimate --points "$tmp/flat.ply" --model "$tmp/trunc" --out "$tmp/m.ply"
  cp -r "$tmp/tiny" "$tmp/mismatch"
  python3 -c "
import json; p='$tmp/mismatch/model.json'; j=json.load(open(p)); j['config']['hidden']=[32,16]; json.dump(j,open(p,'w'))"
  expect_error "estimate config not matching weights" "more than model.pt.s [0-9]* bytes hold" "$refold" estimate --points "$tmp/flat.ply" --model "$tmp/mismatch" --out "$tmp/m.ply"
  rm -f "$tmp/mismatch/model.pt"
  expect_error "estimate model.pt missing" "model.pt is missing" "$refold" estimate --points "$tmp/flat.ply" --model "$tmp/mismatch" --out "$tmp/m.ply"

  "$refold" eval estimation --model "$tmp/tiny" --dataset "$tmp/ds" --every 40 --sequences 1 --examples 1 \
      --per-frame --out "$tmp/report" >/dev/null 2>"$tmp/eval.err" && python3 -c "
import json; j=json.load(open('$tmp/report.json'))
for s in ('main','first_step'):
  for k in ('mu','refined'):
    assert j['table1'][s][k]['test']['mean'] > 0
  for k in ('estimation_ms','refinement_ms'):
    assert j['table2'][s][k]['median'] >= 0
" && [ -s "$tmp/report.md" ] && pass "eval estimation report" || fail "eval estimation report ($(tail -2 "$tmp/eval.err"))"
  # --per-frame: a row per evaluated frame, whose errors average to the report's
  python3 - "$tmp/report.json" "$tmp/report-frames.csv" <<'PY' && pass "eval estimation --per-frame rows match the report" || fail "eval estimation --per-frame"
import csv, json, sys
j = json.load(open(sys.argv[1]))
rows = list(csv.DictReader(open(sys.argv[2])))
for split in ("test", "train"):
    mine = [r for r in rows if r["set"] == "main" and r["split"] == split]
    assert len(mine) == j["frames"][split], (split, len(mine), j["frames"][split])
    for key, col in (("mu", "mu_error"), ("refined", "refined_error")):
        mean = sum(float(r[col]) for r in mine) / len(mine)
        assert abs(mean - j["table1"]["main"][key][split]["mean"]) < 1e-5, (split, key, mean)
    for r in mine:
        assert int(r["manipulation_first"]) <= int(r["frame"]) <= int(r["manipulation_last"]), r
        assert 0 <= int(r["visible_vertices"]) <= 1024 and 0 <= int(r["holding"]) <= 2, r
PY
else
  fail "generate a tiny dataset ($(tail -2 "$tmp/gen.log"))"
fi

expect_error "train vtm missing dataset" "not a dataset directory" "$refold" train vtm --dataset "$tmp/nods" --out "$tmp/x" --quiet
expect_error "train vtm bad preset" "preset" "$refold" train vtm --preset huge --dataset "$tmp/ds" --out "$tmp/x"
"$refold" bench estimate --skip-paper --reps 2 --json | python3 -c "
import json,sys; j=json.load(sys.stdin); assert j['compact_forward_ms']['mean']>0 and j['refinement_ms']['mean']>0" \
  && pass "bench estimate json" || fail "bench estimate json"

# the committed compact model estimates an RGBD frame of the half fold (works on a fresh clone)
if [ -f "$src/models/vtm/model.json" ]; then
  "$refold" sim --manipulation "-1 -1 -1 1 1.4 0" --out "$tmp/half" >/dev/null 2>&1 \
    && "$refold" render-rgbd --mesh "$tmp/half/final.ply" --out "$tmp/rgbd" >/dev/null \
    && "$refold" estimate --color "$tmp/rgbd/color.png" --depth "$tmp/rgbd/depth.png" \
         --camera "$tmp/rgbd/camera.json" --model "$src/models/vtm" --out "$tmp/half_est.ply" \
         --json >"$tmp/half_est.json" && [ -s "$tmp/half_est.ply" ] \
    && pass "estimate an RGBD frame with the committed model" \
    || fail "estimate an RGBD frame with the committed model"
else
  echo "skip committed model: $src/models/vtm is not there"
fi

[ $fails -eq 0 ]
