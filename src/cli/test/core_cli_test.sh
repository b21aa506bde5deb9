#!/usr/bin/env bash
# CLI tests of the foundation commands: help, manip, render, and their bad-input errors.
source "$(dirname "$0")/lib.sh"

"$refold" --help | grep -q "manip" && pass "help lists subcommands" || fail "help lists subcommands"
for sub in manip render; do
  "$refold" $sub --help >/dev/null && pass "$sub --help" || fail "$sub --help"
done

# manip: the half fold moves both hands; settle frames are zero
"$refold" manip --manipulation "-1 -1 -1 1 1.4 0" --json >"$tmp/m.json" || fail "manip json"
python3 - "$tmp/m.json" <<'PY' && pass "manip json content" || fail "manip json content"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["hands"] == 2 and j["settle_frames"] == 40
m = j["motions"]; F = j["motion_frames"]
assert len(m) == F + 40
assert all(abs(v) == 0 for row in m[F:] for v in row)
dx = sum(r[0] for r in m); assert abs(dx - 0.24) < 1e-6, dx
assert abs(j["release"][0][0] - 0.12) < 1e-6
PY
"$refold" manip --manipulation "1 1 nan nan -1 0" --json | python3 -c "
import json,sys; j=json.load(sys.stdin); assert j['hands']==1
assert all(r[3]==0 and r[4]==0 and r[5]==0 for r in j['motions'])" && pass "single-handed moves only hand 0" || fail "single-handed moves only hand 0"

# --arc-height: the paper's circle (1) rises higher than the default 0.8 and takes longer
"$refold" manip --manipulation "-1 -1 -1 1 1.4 0" --arc-height 1 --json >"$tmp/paper.json" || fail "manip --arc-height 1"
python3 - "$tmp/m.json" "$tmp/paper.json" <<'PY' && pass "arc height" || fail "arc height"
import json, sys
flat, paper = (json.load(open(p)) for p in sys.argv[1:3])
def top(j):
    z, best = 0.0, 0.0
    for r in j["motions"]:
        z += r[2]; best = max(best, z)
    return best
# paper: radius (k^2 + h^2) / 2k with k = 0.24 m, h = 0.2 normalized = 0.24/7 m
k, h = 0.24, 0.24 / 7
assert abs(top(paper) - (k * k + h * h) / (2 * k)) < 1e-3, top(paper)
assert top(flat) < 0.85 * top(paper) and top(flat) > 0.75 * top(paper), (top(flat), top(paper))
assert flat["motion_frames"] < paper["motion_frames"]
PY
expect_error "manip arc height 0" "arc-height" "$refold" manip --manipulation "-1 -1 -1 1 1.4 0" --arc-height 0
expect_error "manip arc height not a number" "is not a number" "$refold" manip --manipulation "-1 -1 -1 1 1.4 0" --arc-height high
expect_error "manip wrong count" "expected 6 numbers" "$refold" manip --manipulation "1 2 3"
expect_error "manip not a number" "'abc' is not a number" "$refold" manip --manipulation "-1 -1 -1 1 abc 0"
expect_error "manip grasp outside" "outside the cloth" "$refold" manip --manipulation "-1 -1.5 -1 1 1 0"
printf 'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n' >"$tmp/two.ply"
expect_error "manip non-grid mesh" "32x32" "$refold" manip --manipulation "-1 -1 -1 1 1 0" --from "$tmp/two.ply"
printf 'ply\nformat ascii 1.0\nelement vertex 1024\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n' >"$tmp/trunc.ply"
expect_error "manip truncated mesh" "truncated" "$refold" manip --manipulation "-1 -1 -1 1 1 0" --from "$tmp/trunc.ply"
expect_error "unknown option" "error" "$refold" manip --manipulation "-1 -1 -1 1 1 0" --bogus

# render: writes a PNG; bad output path fails cleanly and leaves nothing
"$refold" render --mesh "$tmp/two.ply" --out "$tmp/pc.png" && [ -s "$tmp/pc.png" ] && pass "render point cloud" || fail "render point cloud"
expect_error "render unwritable" "does not exist" "$refold" render --mesh "$tmp/two.ply" --out "$tmp/nodir/x.png"
expect_error "render missing mesh" "cannot read" "$refold" render --mesh "$tmp/none.ply" --out "$tmp/x.png"
[ -z "$(ls -A "$tmp" | grep -E '\.tmp\.')" ] && pass "no temporary files left" || fail "no temporary files left"

echo "$((fails == 0 ? 1 : 0)) passed, $fails failed" >/dev/null
[ $fails -eq 0 ]
