# Shared preamble of the CLI tests (sourced, not run): $1 is the refold binary.
#   refold  the binary          tmp    a scratch directory removed on exit
#   src     the source tree (REFOLD_SOURCE_DIR from CTest, else found from this file)
#   pass/fail NAME              count failures in $fails
#   expect_error NAME EXPECTED_SUBSTRING CMD...: exit code 2, one stderr line containing the text
#   (a script may redefine stderr_lines, which counts the lines of $tmp/err)
set -u
refold=$1
src=${REFOLD_SOURCE_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
pass() { echo "ok   $1"; }
fail() { echo "FAIL $1"; fails=$((fails + 1)); }
stderr_lines() { wc -l <"$tmp/err"; }
expect_error() {
  local name=$1 want=$2; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  local lines; lines=$(stderr_lines)
  if [ $rc -eq 2 ] && [ "$lines" -eq 1 ] && grep -q -- "$want" "$tmp/err"; then pass "$name"
  else fail "$name (rc=$rc, stderr: $(cat "$tmp/err"))"; fi
}
# write_test_meshes DIR: DIR/flat.ply (the flat 32x32 cloth, ASCII PLY), DIR/small.ply (its first
# 100 vertices: not a grid), DIR/nan.ply (vertex 17 NaN) and DIR/far.ply (vertex 17 at 1e30 m),
# for the bad-input tests
write_test_meshes() {
  python3 - "$1" <<'PY'
import sys
d = sys.argv[1]
def ply(path, pts):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                "property float z\nend_header\n" % len(pts))
        for p in pts: f.write("%s %s %s\n" % p)
flat = [(0.12 * (-1 + 2 * i / 31), 0.12 * (-1 + 2 * j / 31), 0.0) for i in range(32) for j in range(32)]
ply(d + "/flat.ply", flat)
ply(d + "/small.ply", flat[:100])
bad = list(flat); bad[17] = ("nan", 0.0, 0.0)
ply(d + "/nan.ply", bad)
far = list(flat); far[17] = (1e30, 0.0, 0.0)
ply(d + "/far.ply", far)
PY
}
# kill_and_resume WHOLE KILLED CMD...: a training command run twice, to --out WHOLE without a
# break and to --out KILLED with a SIGKILL at a random moment after its first checkpoint, then
# --resume; sets killed=yes, or no when the run had finished before the signal
kill_and_resume() {
  local whole=$1 dir=$2; shift 2
  "$@" --out "$whole" >/dev/null 2>&1
  "$@" --out "$dir" >/dev/null 2>&1 &
  local pid=$!
  for _ in $(seq 1 1200); do [ -f "$dir/checkpoint/state.json" ] && break; sleep 0.05; done
  sleep "0.$((RANDOM % 10))"
  kill -9 $pid 2>/dev/null && killed=yes || killed=no
  wait $pid 2>/dev/null
  [ $killed = no ] || "$@" --out "$dir" --resume >/dev/null 2>&1
}
