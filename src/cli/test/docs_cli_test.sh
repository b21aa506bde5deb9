#!/usr/bin/env bash
# The product's documents as a reader meets them: the results table of README.md and
# docs/results/README.md matches the committed reports, docs/results/ holds the current reports
# only, and a demo report (made here, and the committed one) references only images that exist.
source "$(dirname "$0")/lib.sh"

if python3 "$src/scripts/results_table.py" --check "$src/README.md" "$src/docs/results/README.md" \
     2>"$tmp/err"; then
  pass "the results tables match the committed reports"
else
  fail "results tables ($(cat "$tmp/err"))"
fi

[ "$(wc -w <"$src/README.md")" -le 1200 ] && pass "README.md is at most 1200 words" ||
  fail "README.md has $(wc -w <"$src/README.md") words"

python3 - "$src/docs/results" <<'PY' && pass "docs/results holds the current reports only" || fail "docs/results layout"
import os, sys
d = sys.argv[1]
allowed = {"README.md", "demo"}
for r in ("estimation", "prediction", "correction", "correction-paper", "correction-realtime",
          "correction-realtime-measured", "fabrics"):
    allowed |= {r + ".md", r + ".json"}
extra = [f for f in os.listdir(d) if f not in allowed and not f.endswith(".png")]
assert not extra, extra
for r in ("correction", "correction-paper", "correction-realtime", "correction-realtime-measured"):
    path = os.path.join(d, r + ".json")
    if not os.path.exists(path):
        continue
    import json
    j = json.load(open(path))
    for s in ("none", "slip", "push"):
        for k in ("with_correction", "without_correction"):
            assert j["table4"][s][k] is not None and j["iou"][s][k] is not None, (r, s, k)
    assert j["correction_time_s"]["median"] > 0, r
PY

# every image a report references exists and is a PNG
check_report() {
  python3 - "$1" <<'PY'
import os, re, sys
d = sys.argv[1]
html = open(os.path.join(d, "report.html")).read()
md = open(os.path.join(d, "report.md")).read()
refs = re.findall(r'<img src="([^"]+)"', html) + re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
assert len(refs) >= 8, refs  # outcomes, errors and both filmstrips, in each
for r in refs:
    with open(os.path.join(d, r), "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n", r
PY
}
check_report "$src/docs/results/demo" && pass "the committed demo report's images exist" ||
  fail "committed demo report"
if "$refold" demo --skip-paper --out "$tmp/demo" >"$tmp/out" 2>"$tmp/err"; then
  check_report "$tmp/demo" && pass "a demo report references only images it wrote" || fail "demo report images"
else
  fail "demo (stderr: $(tail -2 "$tmp/err"))"
fi

[ $fails -eq 0 ] && echo "all docs CLI tests passed" || { echo "$fails failed"; exit 1; }
