#!/usr/bin/env python3
"""Joins the training logs of a model made in several runs (a run from scratch, then runs
started from its weights with --init) into one learning curve: samples seen count on from run
to run. Writes CSV columns run, samples, <y> for `refold plot curve`.

  scripts/join_logs.py --y val_mu_error --samples-per-step 32 A/log.csv B/log.csv > joined.csv
"""
import argparse
import csv
import sys

p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
p.add_argument("logs", nargs="+", help="CSV logs in the order the runs were made")
p.add_argument("--y", required=True, help="column to keep (e.g. val_mu_error, val_loss)")
p.add_argument("--samples-per-step", type=float, required=True,
               help="examples per optimizer step (the batch size): samples = step x this")
a = p.parse_args()
out = csv.writer(sys.stdout, lineterminator="\n")
out.writerow(["run", "samples", a.y])
offset = 0.0
for run, path in enumerate(a.logs, 1):
    rows = list(csv.DictReader(open(path)))
    if not rows:
        sys.exit(f"{path}: no rows")
    for r in rows:
        out.writerow([run, offset + float(r["step"]) * a.samples_per_step, r[a.y]])
    offset += float(rows[-1]["step"]) * a.samples_per_step
