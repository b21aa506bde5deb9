#!/usr/bin/env python3
"""The results table of README.md and docs/results/README.md, made from the committed reports.

  scripts/results_table.py                 print the table (Markdown)
  scripts/results_table.py --write F...    replace the table between the markers in each file
  scripts/results_table.py --check F...    exit 1 naming each file whose table differs

The markers are the lines `<!-- results-table -->` and `<!-- /results-table -->`. Paper values
are the paper's Tables I-IV and its fold IoU (0.904, the hardware experiment's average); each
refold value is read from docs/results/<report>.json. A report that is not there yet gives a
row saying so.
"""
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "docs", "results")
BEGIN, END = "<!-- results-table -->", "<!-- /results-table -->"
SCENARIOS = [("none", "undisturbed"), ("slip", "cloth slipping"), ("push", "external interference")]


def load(name):
    path = os.path.join(RESULTS, name + ".json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def f3(x):
    return "%.3f" % x


def verdict(ok, ratio=None):
    if ok:
        return "meets"
    return "**misses**" + (" (%.1f×)" % ratio if ratio else "")


def lower(refold, paper):
    """Lower is better: the verdict for refold's values against the paper's."""
    worst = max(r / p for r, p in zip(refold, paper))
    return verdict(worst <= 1, worst if worst >= 1.5 else None)


def rows():
    out = []
    est = load("estimation")
    if est:
        t1, t2 = est["table1"], est["table2"]
        mu = lambda s: t1[s]["mu"]["test"]["mean"]
        out.append(("I", "estimation error, main set (μ, test)", "0.053", f3(mu("main")),
                    lower([mu("main")], [0.0534]), "estimation"))
        out.append(("I", "estimation error, first step (μ, test)", "0.016", f3(mu("first_step")),
                    lower([mu("first_step")], [0.0156]), "estimation"))
        mats = [mu(m) for m in ("tshirt", "sweater", "swimsuit")]
        out.append(("I", "estimation error, t-shirt / sweater / swimsuit (μ)",
                    "0.024 / 0.023 / 0.023", " / ".join(f3(x) for x in mats),
                    lower(mats, [0.0240, 0.0234, 0.0227]), "estimation"))
        e, r = t2["main"]["estimation_ms"]["mean"], t2["main"]["refinement_ms"]["mean"]
        out.append(("II", "VtM forward / refinement, ms", "3.24 / 142",
                    "%.2f / %.2f" % (e, r), lower([e, r], [3.24, 142]), "estimation"))
    else:
        out.append(("I–II", "estimation", "", "not measured yet", "", "estimation"))
    pred = load("prediction")
    if pred:
        t3 = pred["table3"]
        errs = [t3[n]["test"] for n in ("50", "100", "200")]
        out.append(("III", "prediction error at 50 / 100 / 200 frames (test)",
                    "0.030 / 0.039 / 0.059", " / ".join(f3(x) for x in errs),
                    lower(errs, [0.030, 0.039, 0.059]), "prediction"))
        t = t3["100"]["time_ms"]
        out.append(("III", "prediction time, 100 frames, ms", "10.8", "%.1f" % t,
                    lower([t], [10.8]), "prediction"))
    else:
        out.append(("III", "prediction", "", "not measured yet", "", "prediction"))
    paper_t4 = {"none": (0.022, 0.026), "slip": (0.048, 0.059), "push": (0.031, None)}
    for report, pipeline in (("correction", "default"), ("correction-paper", "paper's")):
        c = load(report)
        if not c:
            out.append(("IV", "outcome error (%s pipeline)" % pipeline, "", "not measured yet", "", report))
            continue
        if c["manipulations"] != 50:
            pipeline += ", %d per scenario" % c["manipulations"]
        for key, name in SCENARIOS:
            w, wo = c["table4"][key]["with_correction"], c["table4"][key]["without_correction"]
            pw, pwo = paper_t4[key]
            paper = f3(pw) + (" / " + f3(pwo) if pwo else " / n/a")
            v = lower([w], [pw])
            if w >= wo:
                v += "; worse than no correction"
            out.append(("IV", "%s, with / without correction (%s)" % (name, pipeline), paper,
                        "%s / %s" % (f3(w), f3(wo)), v, report))
        ious = [c["iou"][k]["with_correction"] for k, _ in SCENARIOS]
        iou = sum(ious) / len(ious)
        out.append(("fold", "IoU with the goal, mean over scenarios (%s)" % pipeline,
                    "0.904", f3(iou), verdict(iou >= 0.904), report))
        t = c["correction_time_s"]["median"]
        out.append(("IV", "time of one correction, s, median (%s)" % pipeline, "1–20", "%.2f" % t,
                    verdict(t <= 20), report))
    for report, clock in (("correction-realtime", "cost model"),
                          ("correction-realtime-measured", "measured times")):
        rt = load(report)
        if not rt:
            continue
        w = [rt["table4"][k]["with_correction"] for k, _ in SCENARIOS]
        wo = [rt["table4"][k]["without_correction"] for k, _ in SCENARIOS]
        v = lower(w, [0.022, 0.048, 0.031])
        worse = [k for (k, _), a, b in zip(SCENARIOS, w, wo) if a >= b]
        if worse:
            v += "; worse than no correction: " + ", ".join(worse)
        out.append(("IV", "realtime, %s: undisturbed / slip / push (default)" % clock, "0.022 / 0.048 / 0.031", " / ".join(f3(x) for x in w), v, report))
    fab = load("fabrics")
    if fab:
        w, wo = fab["iou_mean"]["with_correction"], fab["iou_mean"]["without_correction"]
        v = verdict(w >= 0.904)
        if w <= wo:
            v += "; no better than without correction"
        out.append(("Fig. 9", "IoU, towel's goals on %d fabrics, with / without (default)"
                    % len(fab["fabric_names"]), "0.904", "%s / %s" % (f3(w), f3(wo)), v, "fabrics"))
    return out


def table():
    lines = ["| Table | what | paper | refold | | report |", "| --- | --- | --- | --- | --- | --- |"]
    for t, what, paper, refold, v, report in rows():
        link = "[%s](docs/results/%s.md)" % (report, report)
        lines.append("| %s | %s | %s | %s | %s | %s |" % (t, what, paper, refold, v, link))
    return "\n".join(lines) + "\n"


def block(text, path):
    """`text` with the table between the markers replaced; links relative to `path`'s folder."""
    rel = os.path.relpath(os.path.join(ROOT, "docs", "results"), os.path.dirname(os.path.abspath(path)))
    t = table().replace("](docs/results/", "](%s/" % rel if rel != "." else "](")
    if BEGIN not in text or END not in text:
        sys.exit("%s: no %s ... %s markers" % (path, BEGIN, END))
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + BEGIN + "\n" + t + END + tail


def main(argv):
    if not argv:
        sys.stdout.write(table())
        return 0
    mode, files = argv[0], argv[1:]
    if mode not in ("--write", "--check") or not files:
        sys.stderr.write("usage: results_table.py [--write|--check FILE...]\n")
        return 2
    stale = []
    for path in files:
        with open(path) as f:
            text = f.read()
        new = block(text, path)
        if mode == "--write":
            with open(path, "w") as f:
                f.write(new)
        elif new != text:
            stale.append(path)
    for path in stale:
        sys.stderr.write("%s: results table differs from the reports (scripts/results_table.py "
                         "--write %s)\n" % (path, path))
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
