#!/usr/bin/env bash
# CLI tests of `refold generate` and `refold dataset info|show|check|merge`: tiny datasets
# (one fast manipulation per sequence), determinism across --jobs, resume after kill -9,
# shards + merge, and the bad-input errors (exit 2, one line, nothing lost).
source "$(dirname "$0")/lib.sh"
same_dirs() { diff -r "$1" "$2" >/dev/null; }
digest() { (cd "$1" && find . -type f | sort | xargs md5sum) 2>/dev/null; }

fast=(--manipulations-per-sequence 1 --speed 0.6 --substeps 4 --sequences-per-part 1)
tiny=(--seed 5 "${fast[@]}")

"$refold" generate --help | grep -q "tshirt" && pass "generate --help documents the material sets" \
  || fail "generate --help documents the material sets"

"$refold" generate --sequences 3 --out "$tmp/a" "${tiny[@]}" >"$tmp/gen.out" 2>"$tmp/gen.err" \
  && pass "generate" || fail "generate ($(cat "$tmp/gen.err"))"
grep -q "frames/s" "$tmp/gen.out" && pass "generate reports frames/s" || fail "generate reports frames/s"
grep -q "generate 3/3.*frames/s" "$tmp/gen.err" && pass "generate progress" || fail "generate progress ($(cat "$tmp/gen.err"))"
[ -f "$tmp/a/meta.json" ] && [ -f "$tmp/a/part-00002.h5" ] && pass "layout" || fail "layout"

"$refold" dataset info "$tmp/a" --json >"$tmp/info.json" && python3 - "$tmp/info.json" <<'PY' \
  && pass "dataset info --json" || fail "dataset info --json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["sequences"] == 3 and j["frames"] > 3 * 41, j
assert j["single_handed"] + j["dual_handed"] == 3
assert set(j["redraws"]) == {"diverged", "impossible", "overstretched"}
assert j["splits"] == {"train": 1, "val": 1, "test": 1}
assert j["bytes"] > 0 and j["complete"]
assert j["metadata"]["seed"] == 5 and j["metadata"]["material"] == "default"
PY
"$refold" dataset info "$tmp/a" | grep -q "sequences 3" && pass "dataset info" || fail "dataset info"
"$refold" dataset check "$tmp/a" >/dev/null && pass "dataset check ok" || fail "dataset check ok"
"$refold" dataset show "$tmp/a" --seq 1 --frame 2 --out "$tmp/show.png" && [ -s "$tmp/show.png" ] \
  && pass "dataset show" || fail "dataset show"

# same seed, any --jobs: the same bytes
"$refold" generate --sequences 3 --out "$tmp/b" "${tiny[@]}" --jobs 2 >/dev/null 2>&1
same_dirs "$tmp/a" "$tmp/b" && pass "--jobs 2 gives the same bytes" || fail "--jobs 2 gives the same bytes"

# rerun of a complete dataset: skips everything, changes nothing
before=$(digest "$tmp/a")
"$refold" generate --sequences 3 --out "$tmp/a" "${tiny[@]}" >"$tmp/re.out" 2>/dev/null
[ "$before" = "$(digest "$tmp/a")" ] && grep -q "skipped 3" "$tmp/re.out" && pass "rerun skips complete parts" \
  || fail "rerun skips complete parts ($(cat "$tmp/re.out"))"

# shards in their own directories, merged = a single run
"$refold" generate --sequences 3 --out "$tmp/s0" "${tiny[@]}" --shard 0/2 >/dev/null 2>&1
"$refold" generate --sequences 3 --out "$tmp/s1" "${tiny[@]}" --shard 1/2 >/dev/null 2>&1
expect_error "merge with a missing shard" "none of the inputs" "$refold" dataset merge "$tmp/s0" --out "$tmp/m0"
[ ! -e "$tmp/m0" ] && pass "failed merge writes nothing" || fail "failed merge writes nothing"
"$refold" dataset merge "$tmp/s0" "$tmp/s1" --out "$tmp/m" >/dev/null && same_dirs "$tmp/a" "$tmp/m" \
  && pass "shards merged equal a single run" || fail "shards merged equal a single run"
"$refold" dataset check "$tmp/s0" >"$tmp/check0.out" 2>/dev/null; rc=$?
[ $rc -eq 2 ] && grep -q "part 1 (sequences 1-1): missing" "$tmp/check0.out" && pass "check names the missing part" \
  || fail "check names the missing part (rc=$rc, $(cat "$tmp/check0.out"))"

# kill -9 mid-way, resume with the same command: equals the uninterrupted run ($tmp/a)
"$refold" generate --sequences 3 --out "$tmp/killed" "${tiny[@]}" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 1200); do [ -f "$tmp/killed/part-00000.h5" ] && break; sleep 0.05; done
kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
parts=$(ls "$tmp/killed"/part-*.h5 2>/dev/null | wc -l)
"$refold" generate --sequences 3 --out "$tmp/killed" "${tiny[@]}" >/dev/null 2>&1
if [ "$parts" -lt 3 ] && same_dirs "$tmp/a" "$tmp/killed" && [ -z "$(ls -A "$tmp/killed" | grep tmp)" ]; then
  pass "killed ($parts of 3 parts) and resumed equals uninterrupted"
else fail "killed ($parts of 3 parts) and resumed equals uninterrupted"; fi

# bad input: exit 2, one line, nothing lost
before=$(digest "$tmp/a")
expect_error "other configuration in --out" "another configuration (seed: 5 there, 6 here)" "$refold" generate --sequences 3 --out "$tmp/a" "${fast[@]}" --seed 6
expect_error "other sequence count in --out" "sequences" "$refold" generate --sequences 4 --out "$tmp/a" "${tiny[@]}"
[ "$before" = "$(digest "$tmp/a")" ] && pass "refused run left the dataset as it was" || fail "refused run left the dataset as it was"
cp -r "$tmp/a" "$tmp/c"
truncate -s 2000 "$tmp/c/part-00001.h5"
size=$(stat -c %s "$tmp/c/part-00001.h5")
"$refold" dataset check "$tmp/c" >"$tmp/check.out" 2>"$tmp/check.err"; rc=$?
[ $rc -eq 2 ] && grep -q "part 1 (sequences 1-1)" "$tmp/check.out" && pass "check names the corrupt part" \
  || fail "check names the corrupt part (rc=$rc, $(cat "$tmp/check.out"))"
expect_error "resume over a corrupt part" "part-00001.h5" "$refold" generate --sequences 3 --out "$tmp/c" "${tiny[@]}"
[ "$(stat -c %s "$tmp/c/part-00001.h5")" = "$size" ] && pass "corrupt part kept" || fail "corrupt part kept"
expect_error "show a corrupt part" "part-00001.h5" "$refold" dataset show "$tmp/c" --seq 1 --frame 0 --out "$tmp/x.png"
expect_error "unwritable --out" "cannot create directory" "$refold" generate --sequences 3 --out /proc/refold_no/x "${tiny[@]}"
mkdir -p "$tmp/full_of_other"; echo x >"$tmp/full_of_other/notes.txt"
expect_error "non-empty non-dataset --out" "not empty" "$refold" generate --sequences 3 --out "$tmp/full_of_other" "${tiny[@]}"
expect_error "--shard out of range" "out of range" "$refold" generate --sequences 3 --out "$tmp/d" "${tiny[@]}" --shard 2/2
expect_error "--shard malformed" "expected I/N" "$refold" generate --sequences 3 --out "$tmp/d" "${tiny[@]}" --shard two
expect_error "too few sequences" "at least 3" "$refold" generate --sequences 2 --out "$tmp/d" "${tiny[@]}"
expect_error "unknown material" "tshirt" "$refold" generate --sequences 3 --out "$tmp/d" "${tiny[@]}" --material silk
[ ! -e "$tmp/d" ] && pass "refused generate creates nothing" || fail "refused generate creates nothing"
expect_error "info on a non-dataset" "meta.json" "$refold" dataset info "$tmp/full_of_other"
expect_error "show frame out of range" "frames 0.." "$refold" dataset show "$tmp/a" --seq 0 --frame 100000 --out "$tmp/x.png"
expect_error "show unknown sequence" "no sequence 7" "$refold" dataset show "$tmp/a" --seq 7 --frame 0 --out "$tmp/x.png"
"$refold" generate --sequences 3 --out "$tmp/other" "${fast[@]}" --seed 6 --shard 0/3 >/dev/null 2>&1
expect_error "merge of different configurations" "differ" "$refold" dataset merge "$tmp/a" "$tmp/other" --out "$tmp/m2"

# docs/data-format.md: readable with h5py alone (when h5py is installed)
py=""
for p in python3 /usr/bin/python3; do "$p" -c "import h5py" 2>/dev/null && { py=$p; break; }; done
if [ -n "$py" ]; then
  "$py" - "$tmp/a" <<'PY' && pass "h5py reads a part" || fail "h5py reads a part"
import json, sys, h5py, numpy as np
d = sys.argv[1]
meta = json.load(open(f"{d}/meta.json"))
P = meta["sequences_per_part"]
k = meta["splits"]["test"][0]
with h5py.File(f"{d}/part-{k // P:05d}.h5", "r") as f:
    g = f[f"sequences/{k:06d}"]
    spans = g["spans"][:]
    first, last = spans[0]
    assert g["positions"].shape[1:] == (32, 32, 3) and g["positions"].chunks == (1, 32, 32, 3)
    assert last == g["positions"].shape[0] - 1
    h, m = g["hands"][:], g["motions"][:]
    mf = last - first - 40
    assert np.allclose(m[first:first + mf], h[first + 1:first + mf + 1] - h[first:first + mf], atol=1e-6)
    assert not m[first + mf:].any()
    assert set(json.loads(g.attrs["meta"])["redraws"]) == {"diverged", "impossible", "overstretched"}
PY
else
  echo "skip h5py reads a part (python3-h5py not installed)"
fi

# a run of a dataset whose lock another process holds is refused (here the test holds it, with
# util-linux's flock, as a running generate would); a finished run leaves no lock behind
"$refold" generate --sequences 3 --out "$tmp/locked" "${tiny[@]}" >/dev/null 2>&1
[ -d "$tmp/locked" ] && [ ! -e "$tmp/locked/.generate-0-of-1.lock" ] \
  && pass "a finished run removes its lock" || fail "a finished run removes its lock"
expect_error "a second generate into the same folder" "another refold generate is writing this dataset" \
  flock "$tmp/locked/.generate-0-of-1.lock" "$refold" generate --sequences 3 --out "$tmp/locked" "${tiny[@]}"

# a file named like a part that the dataset does not have
cp -r "$tmp/a" "$tmp/stray" && cp "$tmp/stray/part-00000.h5" "$tmp/stray/part-00007.h5"
"$refold" dataset check "$tmp/stray" >"$tmp/stray.out" 2>/dev/null; rc=$?
[ $rc -eq 2 ] && grep -q "part-00007.h5: not a part of this dataset" "$tmp/stray.out" \
  && pass "check names a stray part file" || fail "check names a stray part file (rc=$rc, $(cat "$tmp/stray.out"))"
# absurd sizes are refused before any work, and nothing is created
expect_error "generate 2e9 sequences" "--sequences must be in .1, 1000000." \
  "$refold" generate --sequences 2000000000 --out "$tmp/huge" "${tiny[@]}"
expect_error "generate a 1e6 displacement" "--max-displacement must be <= 8" \
  "$refold" generate --sequences 3 --max-displacement 1e6 --out "$tmp/huge" "${tiny[@]}"
expect_error "generate a negative seed" "--seed: must be >= 0" \
  "$refold" generate --sequences 3 --out "$tmp/huge" --seed -1 "${fast[@]}"
[ ! -e "$tmp/huge" ] && pass "refused generate runs created nothing" || fail "refused generate runs created nothing"

[ $fails -eq 0 ] && echo "all data CLI tests passed" || echo "$fails data CLI test(s) failed"
exit $((fails > 0))
