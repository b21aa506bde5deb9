#!/usr/bin/env bash
# CLI tests of `refold correct` (one check of the online cycle on a given shape, for a robot's
# own loop): bad input exits 2 with one clear line; with the simulator planner, a goal the plan
# reaches is left alone and a goal it misses gets motions that reach it; no flags is the best
# pipeline, --pipeline paper the paper's.
source "$(dirname "$0")/lib.sh"

"$refold" correct --help >/dev/null && pass "correct --help" || fail "correct --help"

write_test_meshes "$tmp"
printf '{"motions": [[0, 0, 0, 0, 0, 0]]}' >"$tmp/settle_only.json"
printf '[[0.001, 0, 0, 0, 0.001, 0], [0, 0, 0, 0, 0, 0]]' >"$tmp/hand1.json"
"$refold" manip --manipulation "1 1 nan nan -1.0 0" --json >"$tmp/plan.json" || fail "manip --json"

c=("$refold" correct --mesh "$tmp/flat.ply" --grasp "1 1 nan nan" --motions "$tmp/plan.json")
expect_error "correct goal not 32x32" "small.ply" "${c[@]}" --goal "$tmp/small.ply" --out "$tmp/o"
expect_error "correct mesh NaN" "nan.ply" "$refold" correct --mesh "$tmp/nan.ply" --grasp "1 1 nan nan" \
  --motions "$tmp/plan.json" --goal "$tmp/flat.ply" --out "$tmp/o"
expect_error "correct motions missing" "missing.json" "$refold" correct --mesh "$tmp/flat.ply" \
  --grasp "1 1 nan nan" --motions "$tmp/missing.json" --goal "$tmp/flat.ply" --out "$tmp/o"
expect_error "correct nothing left to correct" "no motion frames left" "$refold" correct --mesh "$tmp/flat.ply" \
  --grasp "1 1 nan nan" --motions "$tmp/settle_only.json" --goal "$tmp/flat.ply" --out "$tmp/o"
expect_error "correct moves a hand that holds nothing" "moves hand 1, which --grasp says holds nothing" \
  "$refold" correct --mesh "$tmp/flat.ply" --grasp "1 1 nan nan" --motions "$tmp/hand1.json" \
  --goal "$tmp/flat.ply" --out "$tmp/o"
expect_error "correct grasp outside the cloth" "outside the cloth" "$refold" correct --mesh "$tmp/flat.ply" \
  --grasp "1.5 1 nan nan" --motions "$tmp/plan.json" --goal "$tmp/flat.ply" --out "$tmp/o"
expect_error "correct unknown planner" "unknown planner 'best'" "${c[@]}" --goal "$tmp/flat.ply" --planner best --out "$tmp/o"
expect_error "correct --one-step without the sim planner" "--one-step needs --planner sim" "${c[@]}" \
  --goal "$tmp/flat.ply" --planner net --one-step --out "$tmp/o"
expect_error "correct --optimizer with the sim planner" "--optimizer is the learned predictor's" "${c[@]}" \
  --goal "$tmp/flat.ply" --planner sim --optimizer cem --out "$tmp/o"
expect_error "correct --material with the learned predictor" "--material needs --planner sim" "${c[@]}" \
  --goal "$tmp/flat.ply" --pipeline paper --material tshirt --out "$tmp/o"
expect_error "correct zero threshold" "--threshold must be a finite number > 0" "${c[@]}" --goal "$tmp/flat.ply" \
  --threshold 0 --out "$tmp/o"
expect_error "correct unknown pipeline" "expected best or paper" "${c[@]}" --goal "$tmp/flat.ply" --pipeline fast --out "$tmp/o"
expect_error "correct unknown goal frame" "known: world, cloth" "${c[@]}" --goal "$tmp/flat.ply" --goal-frame table --out "$tmp/o"
expect_error "correct negative --settle" "--settle: Value -1 not in range 0 to 1000" "${c[@]}" --goal "$tmp/flat.ply" --settle -1 --out "$tmp/o"
expect_error "correct missing models names the command" "refold train predictor" "${c[@]}" --goal "$tmp/flat.ply" \
  --pipeline paper --models "$tmp/none" --out "$tmp/o"
[ ! -e "$tmp/o/motions.json" ] && pass "bad input writes no motions" || fail "bad input wrote motions.json"

# the plan's own outcome, and the outcome of a longer fold, as goals
"$refold" sim --manipulation "1 1 nan nan -1.0 0" --out "$tmp/own" --all-frames >/dev/null 2>&1 || fail "sim own"
"$refold" sim --manipulation "1 1 nan nan -1.3 -0.2" --out "$tmp/far" >/dev/null 2>&1 || fail "sim far"

if "${c[@]}" --goal "$tmp/own/final.ply" --planner sim --out "$tmp/keep" >"$tmp/out" 2>"$tmp/err"; then
  python3 - "$tmp/keep" "$tmp/plan.json" <<'PY' && pass "correct leaves a plan that reaches its goal alone" || fail "correct on a reached goal"
import json, os, sys
d, plan = sys.argv[1], json.load(open(sys.argv[2]))
j = json.load(open(os.path.join(d, "decision.json")))
# the robot's simulator from the flat cloth at rest is `refold sim`: it predicts its outcome
assert j["predicted_error"] < 1e-4 and not j["triggered"] and not j["corrected"], j
assert "correction" not in j and j["predicted_mse_after"] == j["predicted_mse"], j
assert j["free_frames"] == plan["motion_frames"] and j["settle_frames"] == plan["settle_frames"], j
m = json.load(open(os.path.join(d, "motions.json")))
assert m["motions"] == plan["motions"] and m["settle_frames"] == plan["settle_frames"]
for f in ["predicted.ply", "corrected.ply", "decision.png"]:
    assert os.path.getsize(os.path.join(d, f)) > 0, f
PY
else
  fail "correct on a reached goal (stderr: $(cat "$tmp/err"))"
fi

if "${c[@]}" --goal "$tmp/far/final.ply" --planner sim --no-one-step --out "$tmp/fix" --json >"$tmp/out" 2>"$tmp/err"; then
  python3 - "$tmp/fix" "$tmp/plan.json" "$tmp/out" <<'PY' && pass "correct moves the release point towards a goal the plan misses" || fail "correct on a missed goal"
import json, os, sys
d, plan = sys.argv[1], json.load(open(sys.argv[2]))
j = json.load(open(os.path.join(d, "decision.json")))
assert json.load(open(sys.argv[3])) == j  # --json prints the decision
assert j["triggered"] and j["corrected"] and j["correction"]["rollouts"] >= 3, j
assert not j["one_step"] and j["threshold"] == 0.001, j
assert j["predicted_mse_after"] < 0.5 * j["predicted_mse"], j
# the goal's fold reaches 0.3 x 0.12 m further along -x (its y shift is small, and in the cloth
# frame the shape decides it, not where the cloth lies)
sx, sy, sz = j["release_shift_m"][0]
assert sx < -0.01 and j["release_shift_m"][1] == [0, 0, 0], j["release_shift_m"]
m = json.load(open(os.path.join(d, "motions.json")))
rows, free = m["motions"], j["free_frames"]
assert len(rows) == len(plan["motions"]) and m["settle_frames"] == plan["settle_frames"]
assert all(r == [0] * 6 for r in rows[free:]), "settle rows moved"
assert all(r[3:] == [0, 0, 0] for r in rows), "the idle hand moved"
total = [sum(r[k] for r in rows) - sum(r[k] for r in plan["motions"]) for k in range(3)]
assert all(abs(a - b) < 1e-9 for a, b in zip(total, j["release_shift_m"][0])), (total, j)
PY
else
  fail "correct on a missed goal (stderr: $(cat "$tmp/err"))"
fi

# mid-fold, as a robot checks: the cloth at frame 40 and the rows still to run; the simulator
# started there at rest predicts the run's own outcome to within a millimetre
python3 - "$tmp/plan.json" "$tmp/rest40.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["motions"] = p["motions"][40:]
p["motion_frames"] -= 40
json.dump(p, open(sys.argv[2], "w"))
PY
if "$refold" correct --mesh "$tmp/own/frame_0040.ply" --start "$tmp/flat.ply" --grasp "1 1 nan nan" \
     --motions "$tmp/rest40.json" --goal "$tmp/own/final.ply" --planner sim --out "$tmp/mid" >"$tmp/out" 2>"$tmp/err"; then
  python3 - "$tmp/mid/decision.json" "$tmp/plan.json" <<'PY' && pass "correct mid-fold predicts the rest of the run" || fail "correct mid-fold"
import json, sys
j, plan = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert j["free_frames"] == plan["motion_frames"] - 40 and not j["triggered"], j
assert j["predicted_error"] < 1e-3 / 0.24, j
PY
else
  fail "correct mid-fold (stderr: $(cat "$tmp/err"))"
fi

# the motions without their settle rows, and --settle putting them back: the same prediction
python3 - "$tmp/plan.json" "$tmp/bare.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
json.dump(p["motions"][:p["motion_frames"]], open(sys.argv[2], "w"))
PY
if "$refold" correct --mesh "$tmp/flat.ply" --grasp "1 1 nan nan" --motions "$tmp/bare.json" --settle 40 \
     --goal "$tmp/far/final.ply" --planner sim --force --out "$tmp/bare" >"$tmp/out" 2>"$tmp/err"; then
  python3 - "$tmp/bare/decision.json" "$tmp/fix/decision.json" <<'PY' && pass "correct --settle appends the settle frames a bare file lacks" || fail "correct --settle"
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert a["settle_frames"] == 40 and a["free_frames"] == b["free_frames"], (a, b)
assert a["predicted_mse"] == b["predicted_mse"], (a["predicted_mse"], b["predicted_mse"])
PY
else
  fail "correct --settle (stderr: $(cat "$tmp/err"))"
fi

# no flags: the best pipeline, the same decision as its three flags spelled out
if "${c[@]}" --goal "$tmp/far/final.ply" --out "$tmp/best" >"$tmp/out" 2>"$tmp/err" &&
   "${c[@]}" --goal "$tmp/far/final.ply" --planner sim --one-step --threshold 0.001 \
     --out "$tmp/spelled" >"$tmp/out" 2>"$tmp/err"; then
  python3 - "$tmp/best" "$tmp/spelled" <<'PY' && pass "correct with no flags is --planner sim --one-step --threshold 0.001" || fail "correct default pipeline"
import json, os, sys
a, b = (json.load(open(os.path.join(d, "decision.json"))) for d in sys.argv[1:])
assert a["pipeline"] == "best" and a["planner"] == "sim" and a["one_step"] and a["threshold"] == 0.001, a
assert a["corrected"], a
for j in (a, b):
    j.pop("predict_s"); j["correction"].pop("time_s"); j["correction"].pop("cpu_s")
assert a == b, (a, b)
m = [open(os.path.join(d, "motions.json")).read() for d in sys.argv[1:]]
assert m[0] == m[1]
PY
else
  fail "correct default pipeline (stderr: $(cat "$tmp/err"))"
fi

if [ -f "$src/models/predictor/model.json" ]; then
  if "${c[@]}" --goal "$tmp/far/final.ply" --models "$src/models" --pipeline paper --optimizer cem --force \
       --out "$tmp/net" >"$tmp/out" 2>"$tmp/err"; then
    python3 - "$tmp/net/decision.json" <<'PY' && pass "correct with the learned predictor and CEM" || fail "correct --planner net"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["pipeline"] == "paper" and j["threshold"] == 0.003 and not j["one_step"], j
assert j["planner"] == "net" and j["optimizer"] == "cem" and j["correction"]["method"] == "cem", j
# CEM keeps the incumbent: never worse than the plan it was given
assert j["corrected"] and j["predicted_mse_after"] <= j["predicted_mse"] + 1e-9, j
PY
  else
    fail "correct --planner net (stderr: $(cat "$tmp/err"))"
  fi
else
  echo "skip correct with the learned predictor: $src/models/predictor is not there yet"
fi

[ $fails -eq 0 ] && echo "all correct-plan CLI tests passed" || { echo "$fails failed"; exit 1; }
