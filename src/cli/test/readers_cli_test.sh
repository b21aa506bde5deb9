# Readers at the boundary (docs/reliability.md): every file a command reads is checked before it
# is allocated for or decoded, and a bad one is one line on stderr and exit 2, naming the file
# as typed. Run by CTest with the built binary as $1.
source "$(dirname "$0")/lib.sh"
cd "$tmp"
write_test_meshes .

# PLY: counts beyond the file, and paths that are not regular files
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n' >huge.ply
expect_error "PLY vertex count beyond the file" "huge.ply: PLY data is truncated: element vertex claims 4000000000" \
  "$refold" sim --manipulation "-1 -1 nan nan 0.5 0" --from huge.ply --out o
mkfifo fifo.ply
expect_error "PLY from a FIFO" "fifo.ply: not a regular file" \
  timeout 20 "$refold" sim --manipulation "-1 -1 nan nan 0.5 0" --from fifo.ply --out o
expect_error "PLY from /dev/zero" "/dev/zero: not a regular file" \
  timeout 20 "$refold" voxelize --points /dev/zero --out o.npy
mkdir dir.ply
expect_error "PLY from a directory" "dir.ply: is a directory" \
  "$refold" voxelize --points dir.ply --out o.npy

# PNG: empty, not a PNG, or a header claiming more pixels than refold reads
"$refold" render-rgbd --mesh flat.ply --out rgbd >/dev/null 2>&1 || fail "render-rgbd"
: >empty.png
expect_error "empty PNG" "empty.png: empty file" \
  "$refold" perceive --color empty.png --depth rgbd/depth.png --camera rgbd/camera.json --out p.ply
expect_error "directory as PNG" "rgbd: is a directory" \
  "$refold" perceive --color rgbd --depth rgbd/depth.png --camera rgbd/camera.json --out p.ply
python3 - <<'PY'
import struct, zlib
ihdr = struct.pack(">IIBBBBB", 100000, 100000, 8, 2, 0, 0, 0)
chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
open("big.png", "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))
PY
expect_error "PNG header of 100000x100000" "big.png: PNG of 100000x100000 pixels" \
  "$refold" perceive --color big.png --depth rgbd/depth.png --camera rgbd/camera.json --out p.ply
[ ! -e p.ply ] && pass "bad PNG writes no cloud" || fail "bad PNG wrote p.ply"

# camera JSON: absurd intrinsics, a bottom row that is not [0, 0, 0, 1]
python3 - <<'PY'
import json
c = json.load(open("rgbd/camera.json"))
c["fx"] = 1e308; json.dump(c, open("fx.json", "w"))
c = json.load(open("rgbd/camera.json"))
c["camera_to_world"][3] = [1, 2, 3, 4]; json.dump(c, open("row.json", "w"))
PY
expect_error "camera fx 1e308" "fx.json: camera: fx must be in (0, 1e6]" \
  "$refold" render-rgbd --mesh flat.ply --camera fx.json --out r2
expect_error "camera bottom row" "row.json: camera: camera_to_world's bottom row" \
  "$refold" render-rgbd --mesh flat.ply --camera row.json --out r2

# motions JSON: too many frames, a runaway hand
python3 -c "
import json
json.dump({'motions': [[0, 0, 0, 0, 0, 0]] * 200000}, open('long.json', 'w'))
json.dump({'motions': [[1e6, 0, 0, 0, 0, 0]]}, open('far.json', 'w'))"
expect_error "motions of 200000 frames" "long.json: 200000 frames of motions, more than 10000" \
  "$refold" predict --mesh flat.ply --grasp "1 1 nan nan" --motions long.json --model "$src/models/predictor" --out pr
expect_error "motion of 1e6 m in a frame" "far.json: frame 0 moves a hand" \
  "$refold" predict --mesh flat.ply --grasp "1 1 nan nan" --motions far.json --model "$src/models/predictor" --out pr

# model folders: a config whose net is far larger than model.pt (or than an int)
"$refold" manip --manipulation "1 1 nan nan -0.5 0" --json >plan.json
python3 - "$src/models/predictor/model.json" <<'PY'
import json, os, sys
def fnv1a64(b):
    h = 1469598103934665603  # refold's offset basis (nn/checkpoint.cc), not the standard one
    for c in b: h = ((h ^ c) * 0x100000001b3) & 0xffffffffffffffff
    return "%016x" % h
for name, field, value in (("wide", "latent", 10**12), ("big", "latent", 65536)):
    j = json.load(open(sys.argv[1]))
    j["config"][field] = value
    os.makedirs(name, exist_ok=True)
    open(name + "/model.pt", "wb").write(b"weights")
    j["weights_bytes"] = 7; j["weights_fnv1a64"] = fnv1a64(b"weights")
    json.dump(j, open(name + "/model.json", "w"))
PY
expect_error "model.json with a latent of 10^12" "wide/model.json: predictor config: latent must be a whole number in \[1, 65536\]" \
  "$refold" predict --mesh flat.ply --grasp "1 1 nan nan" --motions plan.json --model wide --out pr
expect_error "model.json whose net model.pt cannot hold" "model big: model.json's config needs at least" \
  "$refold" predict --mesh flat.ply --grasp "1 1 nan nan" --motions plan.json --model big --out pr

# HDF5: a write that fails for lack of space is one line, not a crash at exit
( trap '' XFSZ; ulimit -f 200; exec "$refold" sim --manipulation "-1 -1 -1 1 1.4 0" --out full ) \
  >out 2>err
rc=$?
[ $rc -eq 2 ] && [ "$(wc -l <err)" -eq 1 ] && grep -q "frames.h5" err \
  && pass "sim on a full disk: exit 2, one line" || fail "sim on a full disk (rc=$rc: $(cat err))"
exit $fails
