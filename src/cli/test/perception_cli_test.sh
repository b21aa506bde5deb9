#!/usr/bin/env bash
# CLI test of the perception commands: render-rgbd -> calibrate -> perceive -> voxelize, and the
# bad-input cases (exit code 2, one line naming the file and the field). $1: the refold binary.
set -u
R=${1:?usage: perception_cli_test.sh path/to/refold}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# expect_error CODE PATTERN cmd...: runs cmd, checks its exit code and that stderr matches
expect_error() {
  local code=$1 pattern=$2
  shift 2
  "$@" >"$T/out" 2>"$T/err"
  local rc=$?
  [ "$rc" = "$code" ] || fail "$* exited $rc, expected $code: $(cat "$T/err")"
  grep -q -- "$pattern" "$T/err" || fail "$* stderr lacks '$pattern': $(cat "$T/err")"
}

# a flat cloth and a lifted corner (written by the sim-free flat mesh helper: an ASCII PLY)
python3 - "$T" <<'PY' || fail "python3 needed to write test meshes"
import math, sys
t = sys.argv[1]
def write(path, pts):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                "property float z\nend_header\n" % len(pts))
        for p in pts: f.write("%.6f %.6f %.6f\n" % p)
flat = [(0.12 * (-1 + 2 * i / 31), 0.12 * (-1 + 2 * j / 31), 0.0) for i in range(32) for j in range(32)]
write(t + "/flat.ply", flat)
a = math.radians(55); ax = (1 / math.sqrt(2), -1 / math.sqrt(2), 0); h = (0.048, 0.048, 0)
def rot(p):
    # Rodrigues rotation about ax through h
    v = [p[k] - h[k] for k in range(3)]
    c, s = math.cos(a), math.sin(a)
    cr = (ax[1] * v[2] - ax[2] * v[1], ax[2] * v[0] - ax[0] * v[2], ax[0] * v[1] - ax[1] * v[0])
    d = sum(ax[k] * v[k] for k in range(3))
    return tuple(h[k] + v[k] * c + cr[k] * s + ax[k] * d * (1 - c) for k in range(3))
lifted = []
for i in range(32):
    for j in range(32):
        u, v = -1 + 2 * i / 31, -1 + 2 * j / 31
        p = (0.12 * u, 0.12 * v, 0.0)
        lifted.append(rot(p) if u + v > 0.8 else p)
write(t + "/lifted.ply", lifted)
print("%.6f %.6f %.6f" % lifted[-1], file=open(t + "/grip.txt", "w"))
with open(t + "/nan.ply", "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n0 0 0\nnan 0 0\n")
with open(t + "/empty.ply", "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n")
PY
GRIP=$(cat "$T/grip.txt")

"$R" render-rgbd --mesh "$T/flat.ply" --seed 1 --out "$T/flat" >/dev/null || fail "render-rgbd flat"
for f in color.png depth.png mask.png camera.json; do
  [ -s "$T/flat/$f" ] || fail "render-rgbd did not write $f"
done
"$R" render-rgbd --mesh "$T/lifted.ply" --grippers "$GRIP" --out "$T/lifted" >/dev/null \
  || fail "render-rgbd lifted"

"$R" calibrate --depth "$T/flat/depth.png" --camera "$T/flat/camera.json" --out "$T/cal.json" \
  >"$T/cal.txt" || fail "calibrate: $(cat "$T/cal.txt")"
grep -q '"calibration"' "$T/cal.json" || fail "calibrated camera lacks the calibration summary"

"$R" perceive --color "$T/lifted/color.png" --depth "$T/lifted/depth.png" --camera "$T/cal.json" \
  --grippers "$GRIP" --out "$T/pts.ply" --mask "$T/mask.png" --voxels "$T/v.npy" >"$T/p.txt" \
  || fail "perceive: $(cat "$T/p.txt")"
[ -s "$T/pts.ply" ] && [ -s "$T/mask.png" ] && [ -s "$T/v.npy" ] || fail "perceive outputs missing"
"$R" perceive --color "$T/lifted/color.png" --depth "$T/lifted/depth.png" --camera "$T/cal.json" \
  --init-mask "$T/mask.png" --out "$T/pts2.ply" >/dev/null || fail "perceive --init-mask"

"$R" voxelize --points "$T/pts.ply" --out "$T/v2.npy" --png "$T/v2.png" >"$T/v.txt" \
  || fail "voxelize: $(cat "$T/v.txt")"
grep -q "voxels occupied" "$T/v.txt" || fail "voxelize summary"
cmp -s "$T/v.npy" "$T/v2.npy" || fail "perceive --voxels and voxelize disagree"

"$R" bench perception --reps 1 --json >"$T/b.json" || fail "bench perception"
grep -q '"frame_ms"' "$T/b.json" || fail "bench perception JSON lacks frame_ms"

# bad input: exit code 2 and a message naming the file and the field
python3 - "$T" <<'PY'
import json, sys
t = sys.argv[1]
cam = json.load(open(t + "/cal.json"))
del cam["fy"]
json.dump(cam, open(t + "/nofy.json", "w"))
PY
expect_error 2 "nofy.json: missing field 'fy'" \
  "$R" perceive --color "$T/flat/color.png" --depth "$T/flat/depth.png" --camera "$T/nofy.json" \
  --out "$T/x.ply"
expect_error 2 "mask.png: depth image must be 16-bit" \
  "$R" perceive --color "$T/flat/color.png" --depth "$T/flat/mask.png" --camera "$T/cal.json" \
  --out "$T/x.ply"
expect_error 2 "v2.png.*differ in size" \
  "$R" perceive --color "$T/v2.png" --depth "$T/flat/depth.png" --camera "$T/cal.json" \
  --out "$T/x.ply"
python3 -c "
import zlib, struct, sys
w, h = 640, 576
raw = b''.join(b'\x00' + b'\x00' * w for _ in range(h))
def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
png = b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 0, 0, 0, 0)) + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b'')
open(sys.argv[1] + '/zero.png', 'wb').write(png)
" "$T"
expect_error 2 "zero.png: mask is empty" \
  "$R" perceive --color "$T/flat/color.png" --depth "$T/flat/depth.png" --camera "$T/cal.json" \
  --init-mask "$T/zero.png" --out "$T/x.ply"
expect_error 2 "nan.ply: point 1 is not finite" "$R" voxelize --points "$T/nan.ply" --out "$T/x.npy"
expect_error 2 "empty.ply: point cloud has no points" "$R" voxelize --points "$T/empty.ply" \
  --out "$T/x.npy"
expect_error 2 "color.png: depth image must be 16-bit" "$R" calibrate --depth "$T/flat/color.png" --camera "$T/cal.json" \
  --out "$T/x.json"
expect_error 2 "nofy.json: missing field 'fy'" "$R" render-rgbd --mesh "$T/flat.ply" \
  --camera "$T/nofy.json" --out "$T/r"
expect_error 2 "--grippers" "$R" render-rgbd --mesh "$T/flat.ply" --grippers "1 2" --out "$T/r"
# a fold that leaves the cloth off the table's centre (x -0.34..-0.10 m, y 0.10..0.34 m, beyond
# the first search square): found whole, its mask within 2 % of the renderer's pixel count
# (the mask's overlap with the renderer's is Segment.FindsTheClothWhereverItLiesOnTheTable)
"$R" sim --manipulation "-1 1 nan nan -1.26 1.27" --out "$T/off" >/dev/null 2>&1 || fail "sim off-centre fold"
rendered=$("$R" render-rgbd --mesh "$T/off/final.ply" --out "$T/offc" | grep -o '[0-9]* visible cloth pixels' | cut -d' ' -f1)
found=$("$R" perceive --color "$T/offc/color.png" --depth "$T/offc/depth.png" --camera "$T/offc/camera.json" \
  --out "$T/off.ply" 2>"$T/err" | grep -o 'mask [0-9]* px' | cut -d' ' -f2) || fail "perceive off-centre fold: $(cat "$T/err")"
[ -n "$found" ] && [ "$rendered" -gt 15000 ] && [ $((100 * found)) -ge $((98 * rendered)) ] &&
  [ $((100 * found)) -le $((102 * rendered)) ] || fail "off-centre fold: mask of ${found:-no} px, the renderer's ${rendered}"
echo "perception CLI: all checks passed"
