#!/usr/bin/python3
"""How much of Table III no positions-only predictor can remove: the simulator restarted from a
test window's start positions alone (velocities zero, the same vertices held, the same hand and
table motions) against the recorded frame `horizon` later. Starts as `refold eval prediction`
draws them (uniform in [0, n - horizon] per manipulation; shorter manipulations left out).
An upper bound: a folded cloth restarted at rest drifts a little in its first frame too.

  PYTHONPATH=build/python scripts/prediction_floor.py --dataset datasets/main
"""
import argparse

import numpy as np
import refold

p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
p.add_argument("--dataset", required=True, help="a dataset directory of `refold generate`")
p.add_argument("--split", default="test")
p.add_argument("--horizons", default="50,100,200")
p.add_argument("--seed", type=int, default=1)
a = p.parse_args()

data = refold.Dataset(a.dataset)
sim = refold.Simulator()
rng = np.random.default_rng(a.seed)
side = 0.24  # the cloth's side, m: errors in cloth lengths


def restart_error(seq, frame, horizon):
    """Mean vertex distance (cloth lengths) of the restarted simulation after `horizon` frames."""
    sim.reset(seq["positions"][frame])
    for hand in range(2):
        vertex = int(seq["grasped"][frame][hand])
        if vertex >= 0:
            sim.grasp(hand, vertex)
    for f in range(frame, frame + horizon):
        sim.step(seq["motions"][f], seq["table"][f + 1] - seq["table"][f])
    return np.linalg.norm(sim.positions - seq["positions"][frame + horizon], axis=1).mean() / side


horizons = [int(h) for h in a.horizons.split(",")]
errors = {h: [] for h in horizons}
for seq_id in data.split(a.split):
    seq = data.sequence(seq_id)
    for first, end in seq["spans"]:
        n = end - first
        for h in horizons:
            if n - 1 >= h:
                errors[h].append(restart_error(seq, first + int(rng.integers(0, n - h)), h))
for h in horizons:
    e = np.array(errors[h])
    print(f"horizon {h}: {len(e)} windows, restart from positions alone: mean {e.mean():.4f}, "
          f"median {np.median(e):.4f} cloth lengths")
