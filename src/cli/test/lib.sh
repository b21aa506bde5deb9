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
