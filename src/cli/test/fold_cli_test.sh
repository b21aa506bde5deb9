#!/usr/bin/env bash
# CLI tests of `refold fold`, `refold eval correction` and `refold demo`: bad input exits 2 with
# one clear line; with the committed models (models/predictor) a short fold writes its outputs.
source "$(dirname "$0")/lib.sh"

for sub in fold demo; do
  "$refold" $sub --help >/dev/null && pass "$sub --help" || fail "$sub --help"
done
"$refold" eval correction --help >/dev/null && pass "eval correction --help" || fail "eval correction --help"

write_test_meshes "$tmp"

fold=("$refold" fold --manipulation "1 1 nan nan -0.3 0" --out "$tmp/o")
expect_error "fold goal not 32x32" "small.ply" "${fold[@]}" --goal "$tmp/small.ply" --models "$tmp/none"
expect_error "fold goal NaN" "nan.ply" "${fold[@]}" --goal "$tmp/nan.ply" --models "$tmp/none"
expect_error "fold start mesh at 1e30 m" "far.ply: vertex 17" "${fold[@]}" --goal "$tmp/flat.ply" --from "$tmp/far.ply" --models "$tmp/none"
expect_error "fold goal missing" "missing.ply" "${fold[@]}" --goal "$tmp/missing.ply" --models "$tmp/none"
expect_error "fold unknown scenario" "unknown scenario 'wind'" "${fold[@]}" --goal "$tmp/flat.ply" --scenario wind --models "$tmp/none"
expect_error "fold unknown estimate" "unknown estimate path" "${fold[@]}" --goal "$tmp/flat.ply" --estimate lidar --models "$tmp/none"
expect_error "fold identify friction without sim planner" "--planner sim" "${fold[@]}" --goal "$tmp/flat.ply" --planner net --identify-friction --models "$tmp/none"
expect_error "fold mid-course without sim planner" "--planner sim" "${fold[@]}" --goal "$tmp/flat.ply" --pipeline paper --mid-course --models "$tmp/none"
expect_error "fold oracle without sim planner" "--planner sim" "${fold[@]}" --goal "$tmp/flat.ply" --pipeline paper --oracle --models "$tmp/none"
expect_error "fold oracle with identify friction" "excludes" "${fold[@]}" --goal "$tmp/flat.ply" --planner sim --oracle --identify-friction --models "$tmp/none"
expect_error "fold unknown pipeline" "expected best or paper" "${fold[@]}" --goal "$tmp/flat.ply" --pipeline fast --models "$tmp/none"
expect_error "fold bad --correct" "--correct must be on or off" "${fold[@]}" --goal "$tmp/flat.ply" --correct maybe --models "$tmp/none"
expect_error "fold bad manipulation" "manipulation" "$refold" fold --manipulation "1 2" --goal "$tmp/flat.ply" --models "$tmp/none" --out "$tmp/o"
expect_error "fold missing models names the command" "refold train predictor" "${fold[@]}" --goal "$tmp/flat.ply" --models "$tmp/none"
expect_error "fold rgbd missing vtm names the command" "refold train" "${fold[@]}" --goal "$tmp/flat.ply" --estimate rgbd --models "$tmp/none"
expect_error "fold negative total trust region" "max_total_release_shift" "${fold[@]}" --goal "$tmp/flat.ply" --max-total-shift -1 --models "$tmp/none"
expect_error "fold unknown calibration" "--calibration: sensed not in" "${fold[@]}" --goal "$tmp/flat.ply" --calibration sensed --models "$tmp/none"
expect_error "fold sensed reference realtime" "which a realtime run (--realtime) does not keep" "${fold[@]}" --goal "$tmp/flat.ply" --calibration sensed-reference --realtime --models "$tmp/none"
expect_error "fold paper pipeline realtime names its calibration" "--calibration sensed-reference sees" "${fold[@]}" --goal "$tmp/flat.ply" --pipeline paper --realtime --models "$tmp/none"
expect_error "fold negative --cem-sigma-mid" "--cem-sigma-mid must be finite and >= 0" "${fold[@]}" --goal "$tmp/flat.ply" --cem-sigma-mid -0.1 --models "$tmp/none"
expect_error "fold unknown planner" "unknown planner 'oracle'" "${fold[@]}" --goal "$tmp/flat.ply" --planner oracle --models "$tmp/none"
expect_error "fold NaN --min-gain" "--min-gain must be a number in \[0, 1)" "${fold[@]}" --goal "$tmp/flat.ply" --min-gain nan --models "$tmp/none"
expect_error "fold --min-gain of 1" "--min-gain: Value 1 not in range" "${fold[@]}" --goal "$tmp/flat.ply" --min-gain 1 --models "$tmp/none"
expect_error "fold zero threshold" "--threshold must be a finite number > 0" "${fold[@]}" --goal "$tmp/flat.ply" --threshold 0 --models "$tmp/none"
expect_error "fold negative time limit" "--time-limit must be finite and >= 0" "${fold[@]}" --goal "$tmp/flat.ply" --time-limit -1 --models "$tmp/none"
expect_error "fold zero rollout threads" "--rollout-threads must be in" "${fold[@]}" --goal "$tmp/flat.ply" --rollout-threads 0 --models "$tmp/none"
expect_error "fold --realtime-speedup without --realtime" "needs --realtime" "${fold[@]}" --goal "$tmp/flat.ply" --realtime-speedup 2 --models "$tmp/none"
expect_error "fold zero --realtime-speedup" "--realtime-speedup must be finite and > 0" "${fold[@]}" --goal "$tmp/flat.ply" --realtime --realtime-speedup 0 --models "$tmp/none"
expect_error "fold --check-cost without --realtime" "--check-cost needs --realtime" "${fold[@]}" --goal "$tmp/flat.ply" --check-cost 0.2 --models "$tmp/none"
expect_error "fold --correction-cost without --check-cost" "--correction-cost needs --check-cost" "${fold[@]}" --goal "$tmp/flat.ply" --realtime --correction-cost 0.2 --models "$tmp/none"
expect_error "fold --check-cost with --realtime-speedup" "give one" "${fold[@]}" --goal "$tmp/flat.ply" --realtime --check-cost 0.2 --realtime-speedup 2 --models "$tmp/none"
expect_error "fold negative iterations" "--max-iterations must be >= 0" "${fold[@]}" --goal "$tmp/flat.ply" --max-iterations -1 --models "$tmp/none"
expect_error "fold zero --fit-accept-ratio" "--fit-accept-ratio must be in (0, 1]" "${fold[@]}" --goal "$tmp/flat.ply" --fit-accept-ratio 0 --models "$tmp/none"
expect_error "fold unknown goal frame" "known: world, cloth" "${fold[@]}" --goal "$tmp/flat.ply" --goal-frame table --models "$tmp/none"
expect_error "demo missing models" "refold train" "$refold" demo --models "$tmp/none" --out "$tmp/d"
expect_error "fold unknown estimate" "known: sim, rgbd, rgbd-model" "${fold[@]}" --goal "$tmp/flat.ply" --estimate camera --models "$tmp/none"
expect_error "demo zero threshold" "threshold must be a finite number > 0" "$refold" demo --threshold 0 --out "$tmp/d"
expect_error "demo unknown planner" "unknown planner 'best'" "$refold" demo --planner best --out "$tmp/d"
expect_error "eval missing dataset" "meta.json" "$refold" eval correction --models "$tmp/none" --dataset "$tmp/nodata" --out "$tmp/r"
expect_error "eval unknown scenario" "unknown scenario" "$refold" eval correction --models "$tmp/none" --dataset "$tmp" --scenarios none,wind --out "$tmp/r"
expect_error "eval bad --correct" "expected both, off or on" "$refold" eval correction --models "$tmp/none" --dataset "$tmp" --correct maybe --out "$tmp/r"
expect_error "eval negative perturbation" "--perturb-translation must be" "$refold" eval correction --models "$tmp/none" --dataset "$tmp" --perturb-translation -1 --out "$tmp/r"
expect_error "eval fabrics unknown fabric" "unknown material 'towel'" "$refold" eval fabrics --models "$tmp/none" --fabrics default,towel --out "$tmp/r"
expect_error "eval fabrics repeated fabric" "fabric 'tshirt' given twice" "$refold" eval fabrics --models "$tmp/none" --fabrics tshirt,tshirt --out "$tmp/r"
expect_error "eval fabrics --material" "not --material" "$refold" eval fabrics --models "$tmp/none" --material tshirt --out "$tmp/r"
expect_error "eval fabrics --identify-fabric with the learned predictor" "--identify-fabric) needs the simulator planner" "$refold" eval fabrics --models "$tmp/none" --pipeline paper --identify-fabric --out "$tmp/r"
expect_error "eval fabrics negative perturbation" "--perturb-rotation must be" "$refold" eval fabrics --models "$tmp/none" --perturb-rotation -1 --out "$tmp/r"
# the six goals attempted on one other fabric by the simulator's own mesh and planner (no nets)
if "$refold" eval fabrics --models "$src/models" --fabrics swimsuit --estimate sim --planner sim \
     --jobs 2 --out "$tmp/fab/fabrics" >"$tmp/out" 2>"$tmp/err"; then
  python3 - "$tmp/fab/fabrics" <<'PY' && pass "eval fabrics writes its report" || fail "eval fabrics report"
import json, os, sys
p = sys.argv[1]
for ext in ["md", "json", "png"]:
    assert os.path.getsize(p + "." + ext) > 0, ext
r = json.load(open(p + ".json"))
assert len(r["runs"]) == 6 and len(r["goals"]) == 6, r["runs"]
f = r["fabrics"]["swimsuit"]
assert 0 < f["with_correction"]["iou"] <= 1 and f["goal_difference"] > 0, f
assert r["robot_model"] == "the goal fabric", r["robot_model"]
PY
else
  fail "eval fabrics ran: $(tail -n 1 "$tmp/err")"
fi

if [ -f "$src/models/predictor/model.json" ]; then
  "$refold" manip --manipulation "1 1 nan nan -0.3 0" >/dev/null 2>&1
  if "$refold" fold --goal "$tmp/flat.ply" --manipulation "1 1 nan nan -0.3 0" --scenario push \
       --models "$src/models" --out "$tmp/f" >"$tmp/out" 2>"$tmp/err"; then
    python3 - "$tmp/f" <<'PY' && pass "fold writes outcome, log, plot, filmstrip" || fail "fold outputs"
import json, os, sys
d = sys.argv[1]
for f in ["outcome.ply", "log.json", "errors.png", "filmstrip.png"]:
    assert os.path.getsize(os.path.join(d, f)) > 0, f
j = json.load(open(os.path.join(d, "log.json")))
assert 0 <= j["iou"] <= 1 and j["outcome_error"] >= 0
assert j["checks"] and all("predicted_error" in c and "corrected" in c and "correction_s" in c and "correction_rollouts" in c for c in j["checks"])
assert j["comparison"]["correct"] is False and j["comparison"]["corrections"] == 0
PY
  else
    fail "fold with the committed models (stderr: $(cat "$tmp/err"))"
  fi
  if "$refold" fold --goal "$tmp/flat.ply" --manipulation "1 1 nan nan -0.3 0" --scenario push \
       --pipeline paper --estimate sim --calibration reference --audit --optimizer cem --models "$src/models" --out "$tmp/g" >"$tmp/out" 2>"$tmp/err"; then
    python3 - "$tmp/g/log.json" <<'PY' && pass "fold --calibration reference --audit logs its calibration and audits every correction" || fail "fold --calibration reference --audit log"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["calibration"] == "reference" and j["comparison"]["calibration"] == "reference"
assert j["pipeline"] == "paper" and j["planner"] == "net" and j["estimate"] == "sim", j
for c in j["checks"]:
    assert ("audit_error_old" in c) == c["corrected"], c
    if c["corrected"]:
        assert c["audit_error_old"] >= 0 and c["audit_error_new"] >= 0
PY
  else
    fail "fold --calibration reference --audit (stderr: $(cat "$tmp/err"))"
  fi
  # no flags (above) is the best pipeline: the same run as its five flags spelled out
  if "$refold" fold --goal "$tmp/flat.ply" --manipulation "1 1 nan nan -0.3 0" --scenario push \
       --estimate rgbd-model --planner sim --identify-friction --one-step --threshold 0.001 \
       --models "$src/models" --out "$tmp/rm" >"$tmp/out" 2>"$tmp/err"; then
    python3 - "$tmp/rm" "$tmp/f" <<'PY' && pass "fold with no flags is the five-flag best pipeline, tracking the cloth from its RGBD points" || fail "fold default pipeline"
import json, os, sys
spelled, default = (json.load(open(os.path.join(d, "log.json"))) for d in sys.argv[1:])
for j in (spelled, default):
    assert j["pipeline"] == "best" and j["estimate"] == "rgbd-model" and j["planner"] == "sim", j
    assert j["identify_friction"] and j["gauss_newton"]["one_step"] and j["threshold"] == 0.001, j
errors = [c["estimate_error"] for c in spelled["checks"]]
# a few millimetres on the 24 cm cloth; the VtM path is off by 0.15-0.46 here
assert errors and max(errors) < 0.03, errors
def outcome(j):
    return [(c["frame"], c["predicted_error"], c["corrected"], c["estimate_error"]) for c in j["checks"]]
assert outcome(spelled) == outcome(default) and spelled["outcome_error"] == default["outcome_error"]
assert spelled["comparison"]["outcome_error"] == default["comparison"]["outcome_error"]
meshes = [open(os.path.join(d, "outcome.ply"), "rb").read() for d in sys.argv[1:]]
assert meshes[0] == meshes[1]
PY
  else
    fail "fold five-flag best pipeline (stderr: $(cat "$tmp/err"))"
  fi
  # --pipeline paper: rendered RGBD through VtM, the learned predictor, Adam, trigger 0.003, the
  # sensed reference calibration and a whole-manipulation trust region of 0.05
  if "$refold" fold --goal "$tmp/flat.ply" --manipulation "1 1 nan nan -0.3 0" --scenario push \
       --pipeline paper --models "$src/models" --out "$tmp/paper" >"$tmp/out" 2>"$tmp/err"; then
    python3 - "$tmp/paper/log.json" <<'PY' && pass "fold --pipeline paper runs the paper's configuration" || fail "fold --pipeline paper"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["pipeline"] == "paper" and j["estimate"] == "rgbd" and j["planner"] == "net", j
assert j["optimizer"] == "adam" and j["threshold"] == 0.003, j
assert not j["identify_friction"] and not j["gauss_newton"]["one_step"], j
assert j["calibration"] == "sensed-reference" and j["max_total_release_shift"] == 0.05, j
PY
  else
    fail "fold --pipeline paper (stderr: $(cat "$tmp/err"))"
  fi
  # realtime: the frame-0 check prepares the planner's Jacobian through the CLI, so the first
  # later correction is one rollout; one check at a time
  if "$refold" sim --manipulation "1 1 nan nan -0.6 0" --out "$tmp/own" >/dev/null 2>&1 &&
     "$refold" fold --goal "$tmp/own/final.ply" --manipulation "1 1 nan nan -0.6 0" --scenario push \
       --estimate sim --no-identify-friction --threshold 0.0001 --realtime --models "$src/models" \
       --out "$tmp/rt" >"$tmp/out" 2>"$tmp/err"; then
    python3 - "$tmp/rt/log.json" <<'PY' && pass "fold --realtime prepares at frame 0 and checks one at a time" || fail "fold --realtime log"
import json, sys
checks = json.load(open(sys.argv[1]))["checks"]
first = checks[0]
# its own outcome as the goal: nothing to correct at frame 0, where the robot waits
assert first["frame"] == 0 and not first["corrected"] and first["busy_frames"] == 0, first
assert first["prepare_s"] > 0.05, first  # simulated the plan once per Jacobian column
later = [c for c in checks if c["corrected"]]
assert later and later[0]["correction_rollouts"] == 1, later  # the push triggers; one step
for a, b in zip(checks, checks[1:]):
    assert b["frame"] - a["frame"] == max(10, a["busy_frames"]), (a, b)
PY
  else
    fail "fold --realtime (stderr: $(cat "$tmp/err"))"
  fi
  # realtime on a cost model: the checks' timing is the model's, so two runs are the same
  for k in 1 2; do
    "$refold" fold --goal "$tmp/own/final.ply" --manipulation "1 1 nan nan -0.6 0" --scenario push \
      --estimate sim --threshold 0.0001 --realtime --check-cost 0.3 --correction-cost 0.2 \
      --models "$src/models" --out "$tmp/cost$k" >"$tmp/out" 2>"$tmp/err" || fail "fold --check-cost (stderr: $(cat "$tmp/err"))"
  done
  python3 - "$tmp/cost1/log.json" "$tmp/cost2/log.json" <<'PY' && pass "fold --realtime --check-cost repeats exactly" || fail "fold --check-cost log"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
keys = ("frame", "busy_frames", "late_frames", "corrected", "predicted_error")
rows = [[c[k] for k in keys] for c in a["checks"]]
assert rows == [[c[k] for k in keys] for c in b["checks"]], (rows, b["checks"])
assert a["outcome_error"] == b["outcome_error"]
for c in a["checks"][1:]:  # ceil(0.3 / 0.04) and ceil(0.5 / 0.04)
    assert c["busy_frames"] == (13 if c["corrected"] else 8), c
assert any(c["corrected"] for c in a["checks"]), a["checks"]
assert a["check_cost_s"] == 0.3 and a["correction_cost_s"] == 0.2
PY
  # a report prefix in a folder that does not exist yet: created before the runs, not after
  if "$refold" generate --sequences 1 --manipulations-per-sequence 1 --test-only --seed 3 \
       --out "$tmp/ds1" >/dev/null 2>&1 &&
     "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --count 1 --scenarios none \
       --planner sim --logs "$tmp/logs" --out "$tmp/new/dir/t4" >"$tmp/out" 2>"$tmp/err" &&
     [ -s "$tmp/new/dir/t4.md" ] && [ -s "$tmp/new/dir/t4.json" ]; then
    pass "eval correction creates the folder of its report"
    python3 - "$tmp/new/dir/t4.json" "$tmp/logs" <<'PY' && pass "eval correction --logs writes each run's check log, as the report scored it" || fail "eval correction --logs"
import json, os, sys
r = json.load(open(sys.argv[1]))
names = sorted(os.listdir(sys.argv[2]))
assert len(names) == len(r["runs"]) == 2, names
for run in r["runs"]:
    log = json.load(open(os.path.join(sys.argv[2], "none-%d-%s.json" % (
        run["sequence"], "with" if run["correct"] else "without"))))
    assert log["outcome_error"] == run["outcome_error"] and log["corrections"] == run["corrections"]
    assert log["checks"] and log["checks"][0]["frame"] == 0, log["checks"][:1]
# the report's estimate statistics are those of the run with correction's checks
log = json.load(open(os.path.join(sys.argv[2], "none-%d-with.json" % r["runs"][0]["sequence"])))
errors = sorted(c["estimate_error"] for c in log["checks"])
e = r["estimate"]["none"]
assert e["checks"] == len(errors) and e["error_max"] == errors[-1], (e, errors)
assert abs(e["error_mean"] - sum(errors) / len(errors)) < 1e-12, (e, errors)
assert errors[0] <= e["error_p90"] <= errors[-1], (e, errors)
assert e["model_only"] == sum(c["estimate_model_only"] for c in log["checks"]), e
assert 0 < e["model_only"] < len(errors), e  # some fits refused (the prior of frame 0), not all
PY
    python3 - "$tmp/new/dir/t4.json" <<'PY' && pass "eval correction splits its error into corrected and never-triggered runs" || fail "eval correction triggered split"
import json, sys
r = json.load(open(sys.argv[1]))
t = r["triggered"]["none"]
n = t["count"] + t["untriggered_count"]
assert n == r["manipulations"], (n, r["manipulations"])
parts = [(t["count"], t["with_correction"]), (t["untriggered_count"], t["untriggered_error"])]
mean = sum(c * e for c, e in parts if c) / n
assert abs(mean - r["table4"]["none"]["with_correction"]) < 1e-12, (mean, r["table4"])
# the table is the default (cloth) frame's column of the both-frames comparison
assert r["settings"]["goal_frame"] == "cloth"
assert r["by_goal_frame"]["cloth"]["none"]["outcome_error"] == r["table4"]["none"]
# per correction: its rollouts and frame, as its times; every check's own time
for run in r["runs"]:
    assert len(run["correction_rollouts"]) == len(run["correction_frames"]) == run["corrections"], run
    assert all(n >= 1 for n in run["correction_rollouts"]), run
assert r["check_time_s"]["count"] >= 1 and r["check_time_s"]["median"] > 0, r["check_time_s"]
# the machine's speed: every check's prediction time over the frames it predicted
p = r["prediction_s_per_frame"]
assert p["count"] >= r["check_time_s"]["count"] and 0 < p["median"] < r["check_time_s"]["max"], p
PY
    # two runs at once: the same report but for its timings
    if "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --count 1 --scenarios none \
         --planner sim --jobs 2 --out "$tmp/t4j2" >"$tmp/out" 2>"$tmp/err"; then
      python3 - "$tmp/new/dir/t4.json" "$tmp/t4j2.json" <<'PY' && pass "eval correction --jobs 2 gives the report of --jobs 1" || fail "eval correction --jobs 2"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert a["table4"] == b["table4"] and a["iou"] == b["iou"] and a["triggered"] == b["triggered"], (a["table4"], b["table4"])
key = lambda r: (r["sequence"], r["correct"], r["outcome_error"], r["corrections"], r["correction_frames"])
assert [key(r) for r in a["runs"]] == [key(r) for r in b["runs"]], (a["runs"], b["runs"])
PY
    else
      fail "eval correction --jobs 2 (stderr: $(cat "$tmp/err"))"
    fi
    if "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --count 1 --scenarios none \
         --planner sim --goal-frame world --correct off --perturb-translation 0.01 \
         --out "$tmp/t4off" >"$tmp/out" 2>"$tmp/err"; then
      python3 - "$tmp/t4off.json" "$tmp/new/dir/t4.json" "$tmp/t4off.md" <<'PY' && pass "eval correction --correct off --goal-frame world runs and scores only what it was asked" || fail "eval correction --correct off --goal-frame world"
import json, sys
r, both = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert [x["correct"] for x in r["runs"]] == [False], r["runs"]
assert r["table4"]["none"]["with_correction"] is None
assert r["settings"]["goal_frame"] == "world" and r["settings"]["perturbation"]["translation_m"] == 0.01
run = r["runs"][0]
assert run["outcome_error"] == run["world"]["outcome_error"] != run["cloth"]["outcome_error"]
# a larger shift of the start: a larger error where the cloth lies
b = [x for x in both["runs"] if not x["correct"]][0]
assert run["world"]["outcome_error"] > b["world"]["outcome_error"], (run, b)
md = open(sys.argv[3]).read()
assert "--goal-frame world" in md and "--correct off" in md and "goal frame **world**" in md
PY
    else
      fail "eval correction --correct off --goal-frame world (stderr: $(tail -2 "$tmp/err"))"
    fi
    # the report names its pipeline: nothing for the best (the default), one word for the paper's
    if "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --count 1 --scenarios none \
         --pipeline paper --correct off --out "$tmp/t4paper" >"$tmp/out" 2>"$tmp/err"; then
      python3 - "$tmp/t4paper" "$tmp/new/dir/t4" <<'PY' && pass "eval correction --pipeline paper records the paper's configuration" || fail "eval correction --pipeline paper"
import json, sys
paper, best = (json.load(open(p + ".json"))["settings"] for p in sys.argv[1:])
assert (paper["estimate"], paper["planner"], paper["optimizer"], paper["threshold"]) == ("rgbd", "net", "adam", 0.003), paper
assert not paper["identify_friction"] and not paper["gauss_newton"]["one_step"], paper
assert (best["estimate"], best["planner"], best["threshold"]) == ("rgbd-model", "sim", 0.001), best
assert best["identify_friction"] and best["gauss_newton"]["one_step"] and best["fit_accept_ratio"] == 0.6, best
commands = [open(p + ".md").read().split("`")[1] for p in sys.argv[1:]]
assert "--pipeline paper" in commands[0] and "--estimate" not in commands[0], commands[0]
assert "--pipeline" not in commands[1] and "--planner" not in commands[1], commands[1]
PY
    else
      fail "eval correction --pipeline paper (stderr: $(tail -2 "$tmp/err"))"
    fi
    # one run of the table redone alone: the same sequence, perturbation and outcome
    seq=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["runs"][0]["sequence"])' "$tmp/new/dir/t4.json")
    if "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --sequences "$seq" \
         --scenarios none --planner sim --correct off --out "$tmp/t4one" >"$tmp/out" 2>"$tmp/err"; then
      python3 - "$tmp/t4one.json" "$tmp/new/dir/t4.json" "$tmp/t4one.md" <<'PY' && pass "eval correction --sequences redoes one run of a table" || fail "eval correction --sequences"
import json, sys
one, both = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
b = [x for x in both["runs"] if not x["correct"]][0]
assert [x["sequence"] for x in one["runs"]] == [b["sequence"]], one["runs"]
assert one["runs"][0]["outcome_error"] == b["outcome_error"], (one["runs"][0], b)
assert "--sequences %d" % b["sequence"] in open(sys.argv[3]).read()
PY
    else
      fail "eval correction --sequences (stderr: $(tail -2 "$tmp/err"))"
    fi
    expect_error "eval --sequences outside the test split" "sequence 999 is not in the test split" \
      "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --sequences 999 \
      --scenarios none --planner sim --out "$tmp/t4bad"
    expect_error "eval --sequences with --count" "excludes" \
      "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --sequences "$seq" --count 1 \
      --scenarios none --planner sim --out "$tmp/t4bad"
    expect_error "eval --sequences listed twice" "listed twice" \
      "$refold" eval correction --models "$src/models" --dataset "$tmp/ds1" --sequences "$seq,$seq" \
      --scenarios none --planner sim --out "$tmp/t4bad"
  else
    fail "eval correction into a new folder (stderr: $(tail -2 "$tmp/err"))"
  fi
  # bench check: every check of the folds timed, the parts and the whole
  if "$refold" bench check --models "$src/models" --runs 1 --json >"$tmp/bench.json" 2>"$tmp/err"; then
    python3 - "$tmp/bench.json" <<'PY' && pass "bench check times the estimate, the prediction and the whole check" || fail "bench check report"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["benchmark"] == "check" and j["estimate"] == "rgbd-model" and j["scenario"] == "push", j
assert j["checks"] >= 10, j  # a check every 10 frames of a ~140-frame fold
for k in ("estimate_ms_median", "prediction_ms_median", "sensor_ms_median"):
    assert 0 < j[k] < j["check_ms_median"] + j["sensor_ms_median"], (k, j)
assert max(j["estimate_ms_median"], j["prediction_ms_median"]) < j["check_ms_median"], j
PY
  else
    fail "bench check (stderr: $(tail -2 "$tmp/err"))"
  fi
  expect_error "bench check with no fold" "--runs" "$refold" bench check --runs 0
else
  echo "skip fold with models: $src/models/predictor is not there yet"
fi

[ $fails -eq 0 ] && echo "all fold CLI tests passed" || { echo "$fails failed"; exit 1; }
