#!/usr/bin/env bash
# CLI tests of `refold sim` and `refold bench sim`: outputs, their content, bad-input errors.
source "$(dirname "$0")/lib.sh"

"$refold" sim --help >/dev/null && pass "sim --help" || fail "sim --help"

# a short single-handed manipulation: all four outputs, consistent with each other
short="1 1 nan nan -0.3 0"
if "$refold" sim --manipulation "$short" --out "$tmp/run" >"$tmp/log" 2>&1; then
  pass "sim runs"
else
  fail "sim runs ($(cat "$tmp/log"))"
fi
for f in final.ply final.png frames.h5 summary.json; do
  [ -s "$tmp/run/$f" ] && pass "writes $f" || fail "writes $f"
done
python3 - "$tmp/run/summary.json" <<'PY' && pass "summary content" || fail "summary content"
import json, sys
j = json.load(open(sys.argv[1]))
F = j["frames"]
assert F == 1 + j["motion_frames"] + 40, j
assert abs(j["simulated_s"] - (F - 1) * 0.04) < 1e-9
assert j["material"]["name"] == "default" and j["material"]["table_friction"] == 0.3
assert j["wall_s"] > 0 and j["max_strain"] < 0.05
PY
head -c 3 "$tmp/run/final.ply" | grep -q ply && pass "final.ply is a PLY" || fail "final.ply is a PLY"

# the same run twice gives the same mesh bytes; --all-frames adds every frame's mesh
"$refold" sim --manipulation "$short" --out "$tmp/run2" --all-frames >/dev/null 2>&1
cmp -s "$tmp/run/final.ply" "$tmp/run2/final.ply" && pass "deterministic" || fail "deterministic"
frames=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["frames"])' "$tmp/run/summary.json")
last=$(printf "frame_%04d.ply" $((frames - 1)))
[ "$(ls "$tmp/run2" | grep -c '^frame_[0-9]*\.ply$')" -eq "$frames" ] && [ ! -e "$tmp/run/frame_0000.ply" ] &&
  cmp -s "$tmp/run2/$last" "$tmp/run2/final.ply" && pass "sim --all-frames writes every frame, the last one final.ply" ||
  fail "sim --all-frames"
python3 - "$tmp/run2/frame_0000.ply" "$tmp/run2/frame_0010.ply" <<'PY' && pass "frame 0 is the flat start, frame 10 has moved" || fail "sim --all-frames frame content"
import struct, sys
def z(path):  # binary little-endian PLY: 1024 vertices of 3 floats after the header
    data = open(path, "rb").read()
    body = data[data.index(b"end_header\n") + len(b"end_header\n"):]
    xyz = struct.unpack("<3072f", body[:3072 * 4])
    return xyz[2::3]
assert max(abs(v) for v in z(sys.argv[1])) < 1e-6
assert max(z(sys.argv[2])) > 0.005  # the held corner is lifted
PY

# chaining: start from the previous result; friction and push are recorded
"$refold" sim --manipulation "-1 -1 nan nan 0.3 0.3" --from "$tmp/run/final.ply" --friction 0.1 \
  --push "0.02 0 5 15" --material tshirt --out "$tmp/run3" >/dev/null 2>&1 &&
  python3 -c "
import json,sys; j=json.load(open('$tmp/run3/summary.json'))
assert j['material']['name']=='tshirt' and abs(j['material']['table_friction']-0.1)<1e-12
assert j['push']==[0.02,0,5,15]" && pass "chained run with friction and push" ||
  fail "chained run with friction and push"

write_test_meshes "$tmp"
expect_error "start mesh with a vertex at 1e30 m" "far.ply: vertex 17" "$refold" sim --from "$tmp/far.ply" --manipulation "$short" --out "$tmp/far"
[ ! -e "$tmp/far" ] && pass "nothing written for a bad start mesh" || fail "nothing written for a bad start mesh"
expect_error "unknown material" "unknown material 'silk'" "$refold" sim --manipulation "$short" --material silk --out "$tmp/x"
expect_error "negative friction" "friction" "$refold" sim --manipulation "$short" --friction -0.2 --out "$tmp/x"
expect_error "push wrong count" "--push" "$refold" sim --manipulation "$short" --push "1 2 3" --out "$tmp/x"
expect_error "push not a number" "not a number" "$refold" sim --manipulation "$short" --push "0.1 0 a 5" --out "$tmp/x"
expect_error "push backwards" "FROM < TO" "$refold" sim --manipulation "$short" --push "0.1 0 9 3" --out "$tmp/x"
expect_error "push past the end" "exceeds the manipulation" "$refold" sim --manipulation "$short" --push "0.1 0 0 100000" --out "$tmp/x"
printf 'ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n' >"$tmp/two.ply"
expect_error "from not a grid" "32x32" "$refold" sim --manipulation "$short" --from "$tmp/two.ply" --out "$tmp/x"
expect_error "bad manipulation" "expected 6 numbers" "$refold" sim --manipulation "1 2" --out "$tmp/x"
[ ! -e "$tmp/x/final.ply" ] && pass "failed runs write nothing" || fail "failed runs write nothing"

"$refold" bench sim --json --repeats 1 | python3 -c "
import json,sys; j=json.load(sys.stdin); assert j['frames_per_second'] > 0 and j['frames'] > 150" &&
  pass "bench sim --json" || fail "bench sim --json"

# the bending models: under isometric bending the presets' diagonal folds differ, with springs
# barely (docs/materials.md)
for b in springs isometric; do
  for m in default swimsuit; do
    "$refold" sim --manipulation "-1 -1 nan nan 1.4 1.4" --material $m --bending $b --out "$tmp/bend-$b-$m" >/dev/null 2>&1
  done
done
python3 - "$tmp" <<'PY' && pass "sim --bending isometric: the swimsuit's fold differs from the towel's" || fail "sim --bending"
import json, struct, sys
def mesh(path):
    data = open(path, "rb").read()
    body = data[data.index(b"end_header\n") + len(b"end_header\n"):]
    return [struct.unpack_from("<3f", body, 12 * i) for i in range(1024)]
def gap(b):
    a, c = mesh(f"{sys.argv[1]}/bend-{b}-default/final.ply"), mesh(f"{sys.argv[1]}/bend-{b}-swimsuit/final.ply")
    return sum(sum((p - q) ** 2 for p, q in zip(u, v)) ** 0.5 for u, v in zip(a, c)) / 1024 / 0.24
assert gap("isometric") > 0.01 and gap("isometric") > 3 * gap("springs"), (gap("isometric"), gap("springs"))
assert json.load(open(f"{sys.argv[1]}/bend-isometric-default/summary.json"))["sim_options"]["bending"] == "isometric"
PY
expect_error "substeps out of range names the flag" "--substeps" \
  "$refold" sim --manipulation "$short" --substeps 0 --out "$tmp/x"
expect_error "bend iterations out of range names the flag" "--bend-iterations" \
  "$refold" sim --manipulation "$short" --bend-iterations 1000 --out "$tmp/x"
expect_error "a negative strain limit names the flag" "--strain-limit" \
  "$refold" sim --manipulation "$short" --strain-limit -0.1 --out "$tmp/x"
if "$refold" sim --manipulation "$short" --strain-limit 0.1 --out "$tmp/limited" >/dev/null 2>&1 &&
   python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["sim_options"]["strain_limit"] == 0.1' \
     "$tmp/limited/summary.json"; then
  pass "sim --strain-limit is recorded in the summary"
else
  fail "sim --strain-limit"
fi
expect_error "unknown bending model" "unknown bending model 'plate' (known: isometric, springs)" \
  "$refold" sim --manipulation "$short" --bending plate --out "$tmp/x"

# the textile tests: JSON with the measured and expected numbers; bad input named
"$refold" bench cantilever --material default --bending isometric --json | python3 -c "
import json,sys; j=json.load(sys.stdin); r=j['materials'][0]
assert j['benchmark'] == 'cantilever' and j['bending'] == 'isometric' and r['material'] == 'default'
assert abs(r['expected_bending_length_m'] - (30e-6 / (0.30 * 9.81)) ** (1 / 3)) < 1e-9
assert 0.6 < r['ratio'] < 1.1 and len(r['droop_deg']) == len(r['overhang_m'])" &&
  pass "bench cantilever --json" || fail "bench cantilever --json"
"$refold" bench drape --material swimsuit --json | python3 -c "
import json,sys; r=json.load(sys.stdin)['materials'][0]; assert 0 < r['drape_coefficient'] < 1" &&
  pass "bench drape --json" || fail "bench drape --json"
"$refold" bench stretch --material tshirt --load 0.5 --json | python3 -c "
import json,sys; j=json.load(sys.stdin); r=j['materials'][0]
assert j['load_n'] == 0.5 and r['strain'] > 0 and abs(r['expected_strain'] - (0.5 + 0.187 * 0.24 ** 2 * 9.81 / 2) / (414 * 0.24)) < 1e-6" &&
  pass "bench stretch --json" || fail "bench stretch --json"
expect_error "bench cantilever unknown material" "unknown material 'silk'" "$refold" bench cantilever --material silk
expect_error "bench stretch absurd load" "load" "$refold" bench stretch --load 1e9

[ $fails -eq 0 ]
