"""Times FoldEnv.step against the simulator's frame (docs/python.md, "The environment").

PYTHONPATH=build/python /usr/bin/python3 bench/env_bench.py [REFOLD_CLI]
Prints the CPU time per step of FoldEnv (mesh observations, the half fold's plan) and per frame
of Simulator.run and of `refold bench sim` in the same run.
"""

import json
import subprocess
import sys
import time

import refold

HALF_FOLD = "-1 -1 -1 1 1.4 0"


def env_step_s(repeats=5):
    best = float("inf")
    for _ in range(repeats):
        env = refold.FoldEnv(manipulation=HALF_FOLD)
        _, info = env.reset()
        start = time.process_time()
        for action in info["plan"]:
            env.step(action)
        # the last step also settles: count its frames too
        frames = len(info["plan"]) + 40
        best = min(best, (time.process_time() - start) / frames)
    return best


def run_frame_s(repeats=5):
    best = float("inf")
    for _ in range(repeats):
        sim = refold.Simulator()
        start = time.process_time()
        run = sim.run(HALF_FOLD)
        best = min(best, (time.process_time() - start) / (run["positions"].shape[0] - 1))
    return best


if __name__ == "__main__":
    cli = sys.argv[1] if len(sys.argv) > 1 else "build/refold"
    bench = json.loads(subprocess.run([cli, "bench", "sim", "--json", "--repeats", "5"],
                                      capture_output=True, text=True, check=True).stdout)
    env, run = env_step_s(), run_frame_s()
    cxx = 1.0 / bench["frames_per_second"]
    print(json.dumps({"env_step_us": env * 1e6, "simulator_run_frame_us": run * 1e6,
                      "refold_bench_sim_frame_us": cxx * 1e6, "env_over_bench": env / cxx},
                     indent=2))
