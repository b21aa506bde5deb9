#!/usr/bin/env bash
# The committed Table IV reports are the current code's: the first test manipulation of each
# scenario, rerun here with and without correction on the same sequence (generated as
# scripts/reproduce.sh makes datasets/test-main, whose sequence 0 it is), ends where
# docs/results/correction.json, correction-paper.json and correction-realtime.json say. A change
# that moves a report's numbers fails here until the report is remade. (The measured-time
# realtime report depends on the machine's speed and is not rerun.)
source "$(dirname "$0")/lib.sh"

if ! "$refold" generate --sequences 1 --seed 202 --manipulations-per-sequence 1 --test-only \
     --jobs 1 --out "$tmp/test-main" >"$tmp/out" 2>"$tmp/err"; then
  fail "generate the first test sequence (stderr: $(tail -2 "$tmp/err"))"
fi
T=(--models "$src/models" --dataset "$tmp/test-main" --count 1 --scenarios none,slip,push)
rerun() {  # NAME EVAL-OPTIONS...: rerun report NAME's first manipulations and compare
  local name=$1; shift
  if ! "$refold" eval correction "${T[@]}" "$@" --out "$tmp/$name" >"$tmp/out" 2>"$tmp/err"; then
    fail "$name: eval correction (stderr: $(tail -2 "$tmp/err"))"; return
  fi
  if python3 - "$src/docs/results/$name.json" "$tmp/$name.json" 2>"$tmp/cmp" <<'PY'; then
import json, sys
committed, rerun = (json.load(open(p)) for p in sys.argv[1:])
key = lambda r: (r["scenario"], r["sequence"], r["correct"])
old = {key(r): r["outcome_error"] for r in committed["runs"]}
runs = rerun["runs"]
assert len(runs) == 6, len(runs)
for r in runs:
    k = key(r)
    assert abs(r["outcome_error"] - old[k]) <= 1e-6, (k, r["outcome_error"], old[k])
PY
    pass "$name: the first manipulation of each scenario ends as the committed report says"
  else
    fail "$name: rerun differs from the committed report ($(tail -1 "$tmp/cmp"))"
  fi
}
rerun correction
rerun correction-paper --pipeline paper
rerun correction-realtime --realtime --check-cost 0.25 --correction-cost 0.24

[ $fails -eq 0 ] && echo "all reports CLI tests passed" || { echo "$fails failed"; exit 1; }
