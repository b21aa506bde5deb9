#!/usr/bin/env bash
# Fuzzes refold's readers with libFuzzer (docs/reliability.md): builds fuzz/ in build-fuzz with
# clang-14, ASan and UBSan (-DREFOLD_FUZZ=ON), writes seed corpora from the project's own
# outputs (a release `refold`: $REFOLD, else build-rel/refold, else build/refold), and runs each
# harness for its share of SECONDS (default 600) with 1 GiB memory limits.
#   scripts/fuzz.sh [SECONDS [HARNESS...]]   exit 1 when any harness found a crash, leak or big
#                                            allocation; HARNESS: some of the six (default all)
# Findings go to build-fuzz/findings/HARNESS/; the corpora grow in build-fuzz/corpus/HARNESS/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
build=build-fuzz
harnesses=(ply_fuzz npy_fuzz rgbd_fuzz motions_fuzz h5_fuzz model_fuzz)
if [ $# -gt 1 ]; then
  for h in "${@:2}"; do
    [[ " ${harnesses[*]} " == *" $h "* ]] || { echo "fuzz: no harness $h (${harnesses[*]})" >&2; exit 2; }
  done
  harnesses=("${@:2}")
fi
refold=${REFOLD:-}
for r in "$refold" build-rel/refold build/refold; do
  if [ -n "$r" ] && [ -x "$r" ]; then refold=$r; break; fi
done
[ -x "$refold" ] || { echo "fuzz: no refold binary for the seeds (scripts/build.sh, or REFOLD=PATH)" >&2; exit 2; }
command -v clang++-14 >/dev/null || { echo "fuzz: clang++-14 missing (scripts/setup.sh --fuzz)" >&2; exit 2; }

export CCACHE_BASEDIR=$PWD
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DREFOLD_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 >/dev/null
targets=("${harnesses[@]}")
[[ " ${targets[*]} " == *" h5_fuzz "* ]] || targets+=(h5_fuzz)  # it writes the HDF5 seeds
cmake --build "$build" -j "${REFOLD_JOBS:-$(nproc)}" --target "${targets[@]}"

# Seeds: small outputs of the project's own commands, packed as each harness reads them.
seeds=$build/seeds
rm -rf "$seeds"
mkdir -p "$seeds"
"$refold" sim --manipulation "-1 -1 nan nan 0.3 0" --out "$seeds/sim" >/dev/null
"$refold" manip --manipulation "-1 -1 -1 1 1.4 0" --json >"$seeds/motions.json"
"$refold" voxelize --points "$seeds/sim/final.ply" --out "$seeds/voxels.npy" >/dev/null
python3 - "$seeds" <<'PY'
import json, sys
d = sys.argv[1]
# a 32 x 24 camera, the default one scaled down, so that its PNGs are a few KiB
cam = {"width": 32, "height": 24, "fx": 20.85, "fy": 20.85, "cx": 15.5, "cy": 11.5,
       "depth_unit": 0.001,
       "camera_to_world": [[0, -0.7071068, 0.7071068, -0.6], [-1, 0, 0, 0],
                           [0, -0.7071068, -0.7071068, 0.6], [0, 0, 0, 1]]}
json.dump(cam, open(d + "/small_camera.json", "w"))
with open(d + "/flat_ascii.ply", "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 1024\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n")
    for i in range(32):
        for j in range(32):
            f.write("%g %g 0\n" % (0.12 * (-1 + 2 * i / 31), 0.12 * (-1 + 2 * j / 31)))
    f.write("3 0 1 32\n")
PY
"$refold" render-rgbd --mesh "$seeds/sim/final.ply" --camera "$seeds/small_camera.json" \
  --out "$seeds/rgbd" >/dev/null
mkdir -p "$seeds/h5"
REFOLD_FUZZ_WRITE_SEEDS=$seeds/h5 "$build/fuzz/h5_fuzz"
python3 - "$seeds" models <<'PY'
import json, os, shutil, struct, sys
d, models = sys.argv[1], sys.argv[2]
def corpus(name):
    p = os.path.join(d, "corpus", name); os.makedirs(p, exist_ok=True); return p
def put(name, seed, data):
    open(os.path.join(corpus(name), seed), "wb").write(data)
read = lambda p: open(p, "rb").read()
put("ply_fuzz", "final.ply", read(d + "/sim/final.ply"))
put("ply_fuzz", "flat_ascii.ply", read(d + "/flat_ascii.ply"))
# small clouds in both formats, so that most mutations are of the header and the lists
xyz = "property float x\nproperty float y\nproperty float z\n"
face = "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
put("ply_fuzz", "quad_ascii.ply", ("ply\nformat ascii 1.0\nelement vertex 4\n" + xyz + face +
    "0 0 0\n0.1 0 0\n0.1 0.1 0\n0 0.1 0.01\n3 0 1 2\n3 0 2 3\n").encode())
body = b"".join(struct.pack("<3f", *p) for p in ((0, 0, 0), (0.1, 0, 0), (0.1, 0.1, 0), (0, 0.1, 0)))
body += b"".join(struct.pack("<B3i", 3, *f) for f in ((0, 1, 2), (0, 2, 3)))
put("ply_fuzz", "quad_binary.ply", ("ply\nformat binary_little_endian 1.0\nelement vertex 4\n" +
    xyz + face).encode() + body)
put("npy_fuzz", "voxels.npy", read(d + "/voxels.npy"))
put("motions_fuzz", "motions.json", read(d + "/motions.json"))
put("motions_fuzz", "rows.json", b"[[0.001, 0, 0, 0, 0, 0], [[0, 0, 0.002], [0, 0, 0]]]")
for f in ("two_frames.h5", "empty.h5"):  # written by h5_fuzz itself with the project's writer
    put("h5_fuzz", f, read(os.path.join(d, "h5", f)))
# the parts earlier runs found and refold handles (regression tests in src/data/test),
# rechecked under ASan each run
regressions = "src/data/test/fuzz"
for f in sorted(os.listdir(regressions)):
    if os.path.isfile(os.path.join(regressions, f)):
        put("h5_fuzz", "regression-" + f, read(os.path.join(regressions, f)))
# rgbd_fuzz: [u32 n][camera][u32 m][colour PNG][depth PNG]
cam, color, depth = (read(os.path.join(d, "rgbd", f)) for f in ("camera.json", "color.png", "depth.png"))
pack = lambda *parts: b"".join(struct.pack("<I", len(p)) + p for p in parts[:-1]) + parts[-1]
put("rgbd_fuzz", "rgbd", pack(cam, color, depth))
put("rgbd_fuzz", "mask_as_depth", pack(cam, color, read(os.path.join(d, "rgbd", "mask.png"))))
# model_fuzz: the committed models' model.json, re-hashed for the harness's model.pt "weights"
def fnv1a64(b):
    h = 1469598103934665603  # refold's offset basis (nn/checkpoint.cc), not the standard one
    for c in b: h = ((h ^ c) * 0x100000001b3) & 0xffffffffffffffff
    return "%016x" % h
for name in sorted(os.listdir(models)):
    p = os.path.join(models, name, "model.json")
    if not os.path.isfile(p): continue
    j = json.load(open(p))
    j["weights_bytes"] = 7
    j["weights_fnv1a64"] = fnv1a64(b"weights")
    put("model_fuzz", name + ".json", json.dumps(j, indent=2).encode())
PY

export LSAN_OPTIONS=suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0
# A request over ASan's 1 TiB maximum (HDF5's metadata cache asks for 2^63 bytes on a corrupt
# size) returns NULL, as malloc does outside ASan, where HDF5 then fails the read; ASan would
# abort. Allocations over 1 GiB that succeed are still findings (-malloc_limit_mb).
export ASAN_OPTIONS=allocator_may_return_null=1
share=$(( seconds / ${#harnesses[@]} ))
[ "$share" -ge 1 ] || share=1
status=0
for h in "${harnesses[@]}"; do
  corpus=$build/corpus/$h findings=$build/findings/$h
  mkdir -p "$corpus" "$findings"
  cp -n "$seeds/corpus/$h/"* "$corpus/" 2>/dev/null || true
  log=$build/$h.log
  echo "fuzz: $h for ${share} s ($(ls "$corpus" | wc -l) inputs in its corpus)"
  if ! "$build/fuzz/$h" "$corpus" -max_total_time="$share" -rss_limit_mb=1024 \
       -malloc_limit_mb=1024 -timeout=20 -print_final_stats=1 -artifact_prefix="$findings/" \
       >"$log" 2>&1; then
    echo "fuzz: $h FOUND A PROBLEM; see $log and $findings/" >&2
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$log" | sed "s/^/  /" || true
done
rm -f /dev/shm/refold-fuzz-* 2>/dev/null || true
rm -rf /dev/shm/refold-fuzz-*-model 2>/dev/null || true
exit $status
