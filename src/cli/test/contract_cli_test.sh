#!/usr/bin/env bash
# CLI tests of the error contract (docs/reliability.md): absurd flag values, NaN and negative
# unsigned numbers are refused in one line with exit 2; options are named as the user typed
# them; a command that writes several files writes all of them or none, and creates no folder
# before its inputs are checked. $1: the refold binary.
source "$(dirname "$0")/lib.sh"
write_test_meshes "$tmp"
M="-1 -1 nan nan 1.4 1.4"
# after a refused command nothing new may exist under $tmp but what the test made itself
snapshot() { (cd "$tmp" && find . | grep -v -e '^./err$' -e '^./out$' | sort); }

# numbers: NaN, infinities and -1 for an unsigned option are refused by every command
expect_error "sim --friction nan" "--friction: must be a finite number" \
  "$refold" sim --manipulation "$M" --friction nan --out "$tmp/s"
expect_error "sim --friction inf" "--friction: must be a finite number" \
  "$refold" sim --manipulation "$M" --friction inf --out "$tmp/s"
expect_error "eval correction --seed -1" "--seed: must be >= 0" \
  "$refold" eval correction --dataset "$tmp/none" --out "$tmp/r" --seed -1
expect_error "a displacement of 1e6" "longer than 8 normalized units" \
  "$refold" sim --manipulation "-1 -1 nan nan 1e6 0" --out "$tmp/s"
expect_error "predict --settle 1e8" "--settle" \
  "$refold" predict --mesh "$tmp/flat.ply" --grasp "-1 -1 nan nan" --motions "$tmp/none.json" \
  --model "$tmp/none" --out "$tmp/p" --settle 100000000
expect_error "render --size 0" "--size" "$refold" render --mesh "$tmp/flat.ply" --out "$tmp/r.png" --size 0
# an options struct's field is reported as the flag that sets it
expect_error "train vtm --batch 0 names the flag" "--batch must be >= 1" \
  "$refold" train vtm --dataset "$tmp/none" --out "$tmp/t" --batch 0
[ -e "$tmp/s" ] || [ -e "$tmp/t" ] || [ -e "$tmp/r.png" ] && fail "refused commands wrote nothing" \
  || pass "refused commands wrote nothing"

# outputs: a folder where a file goes, a file where a folder goes, bad input before any folder
mkdir -p "$tmp/adir"
touch "$tmp/afile"
expect_error "render --out names a folder" "it is an existing folder" \
  "$refold" render --mesh "$tmp/flat.ply" --out "$tmp/adir"
expect_error "sim --out names a file" "--out $tmp/afile: exists and is not a folder" \
  "$refold" sim --manipulation "$M" --out "$tmp/afile"
before=$(snapshot)
expect_error "sim --from far mesh" "within 10 m" \
  "$refold" sim --manipulation "$M" --from "$tmp/far.ply" --out "$tmp/new/run"
[ "$before" = "$(snapshot)" ] && pass "a refused sim creates no output folder" \
  || fail "a refused sim creates no output folder ($(diff <(echo "$before") <(snapshot)))"

# sim writes its four files as a set: here all of them, and no staging folder is left
if "$refold" sim --manipulation "$M" --substeps 4 --out "$tmp/ok/run" >/dev/null 2>"$tmp/err"; then
  n=$(ls -A "$tmp/ok/run" | wc -l)
  hidden=$(ls -A "$tmp/ok" "$tmp/ok/run" | grep -c '^\.' || true)
  [ "$n" -eq 4 ] && [ "$hidden" -eq 0 ] && pass "sim writes final.ply, final.png, frames.h5, summary.json" \
    || fail "sim output set ($(ls -A "$tmp/ok" "$tmp/ok/run"))"
else fail "sim runs ($(cat "$tmp/err"))"; fi

# estimate: a bad --sigma path is found before --out and --mu are written
if [ -f "$src/models/vtm/model.json" ]; then
  before=$(snapshot)
  expect_error "estimate --sigma names a folder" "it is an existing folder" \
    "$refold" estimate --model "$src/models/vtm" --points "$tmp/flat.ply" --out "$tmp/e.ply" \
    --mu "$tmp/mu.ply" --sigma "$tmp/adir"
  [ "$before" = "$(snapshot)" ] && pass "a refused estimate writes neither --out nor --mu" \
    || fail "a refused estimate writes neither --out nor --mu ($(diff <(echo "$before") <(snapshot)))"
else
  echo "skip estimate output set (no committed VtM model)"
fi

# perceive: a frame whose depth holds nothing leaves no --mask behind
if "$refold" render-rgbd --mesh "$tmp/flat.ply" --out "$tmp/rgbd" >/dev/null 2>"$tmp/err"; then
  python3 - "$tmp/rgbd/depth.png" "$tmp/zero_depth.png" <<'PY'
import struct, sys, zlib
w, h = struct.unpack(">II", open(sys.argv[1], "rb").read()[16:24])  # the IHDR of the real frame
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
raw = b"".join(b"\0" + b"\0\0" * w for _ in range(h))  # 16-bit grey, all zero
open(sys.argv[2], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0))
                              + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
PY
  before=$(snapshot)
  "$refold" perceive --color "$tmp/rgbd/color.png" --depth "$tmp/zero_depth.png" \
    --camera "$tmp/rgbd/camera.json" --out "$tmp/pts.ply" --mask "$tmp/mask.png" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  [ $rc -eq 2 ] && [ "$before" = "$(snapshot)" ] && pass "perceive on an empty depth writes no --mask" \
    || fail "perceive on an empty depth writes no --mask (rc=$rc, $(cat "$tmp/err"), $(diff <(echo "$before") <(snapshot)))"
else fail "render-rgbd runs ($(cat "$tmp/err"))"; fi

[ $fails -eq 0 ] && echo "all contract CLI tests passed" || echo "$fails contract CLI test(s) failed"
exit $((fails > 0))
