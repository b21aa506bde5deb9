"""A robot-style loop: the world pushes the table while the robot folds; every 10 frames the
robot observes the cloth and lets refold check and correct the rest of its motions.

PYTHONPATH=build/python /usr/bin/python3 examples/robot_loop.py [--scenario push] [--rgbd]

With --rgbd the shape comes from the simulated camera through the VtM estimator (models/vtm);
otherwise the loop reads the simulator's mesh, as a robot with a perfect tracker would. It
prints the outcome's error to the goal (Table IV's, cloth lengths) with and without the
corrections. Measured on a 2-core x86-64 CPU, the half fold under the push: 0.0321 without;
with the default trigger (0.001) no check triggers; with --threshold 0.0001, 0.0052 after 7
corrections; with --threshold 0.0001 --rgbd, 0.1486 after 14 (the committed VtM's estimates
are too far off to correct through: docs/estimation.md).
"""

import argparse
import os

import numpy as np

import refold

HERE = os.path.dirname(os.path.abspath(__file__))


def fold(manipulation, scenario, correct, every, threshold, estimator=None):
    env = refold.FoldEnv(manipulation=manipulation, scenario=scenario,
                         observe="rgbd" if estimator else "mesh")
    obs, info = env.reset(seed=1)
    plan = info["plan"].copy()
    grasped = info["grasped"]
    corrector = refold.Corrector(settle_frames=40, threshold=threshold)
    corrector.begin(obs["mesh"], info["goal"])
    if estimator:
        estimator.reset(obs["mesh"])
    executed = []
    f, terminated, corrections = 0, False, 0
    while not terminated:
        if correct and f % every == 0 and f < len(plan):
            if estimator:
                mesh = estimator.from_rgbd(obs["color"], obs["depth"], obs["camera"])["mesh"]
            else:
                mesh = obs["mesh"]
            d = corrector.check(mesh, grasped, np.array(executed).reshape(-1, 2, 3), plan[f:])
            if d["corrected"]:
                plan[f:] = d["motions"]
                corrections += 1
        obs, reward, terminated, _, step = env.step(plan[f])
        executed.append(plan[f])
        f += 1
    return step["error"], corrections


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--manipulation", default="-1 -1 -1 1 1.4 0")
    parser.add_argument("--scenario", default="push", choices=["none", "slip", "push"])
    parser.add_argument("--every", type=int, default=10, help="frames between checks")
    parser.add_argument("--threshold", type=float, default=0.001,
                        help="trigger: predicted normalized MSE to the goal (refold's best: 0.001)")
    parser.add_argument("--rgbd", action="store_true", help="estimate the shape from RGBD")
    a = parser.parse_args()
    estimator = None
    if a.rgbd:
        estimator = refold.Estimator.load(os.path.join(HERE, "..", "models", "vtm"))
    without, _ = fold(a.manipulation, a.scenario, False, a.every, a.threshold)
    with_, n = fold(a.manipulation, a.scenario, True, a.every, a.threshold, estimator)
    print("%s, scenario %s: error to the goal %.4f without correction, %.4f with %d "
          "correction(s) (cloth lengths)" % (a.manipulation, a.scenario, without, with_, n))


if __name__ == "__main__":
    main()
