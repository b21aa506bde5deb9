"""Simulate a fold and draw it with matplotlib: the cloth at the start, halfway through the
hands' motion and after it has settled, with the hands' paths.

    PYTHONPATH=build/python /usr/bin/python3 examples/plot_fold.py \
        --manipulation "-1 -1 -1 1 1.4 0" --material tshirt --out fold.png

Prints the number of frames, the final mesh's IoU with the flat cloth and where it wrote the
picture. Needs python3-matplotlib (scripts/setup.sh installs it).
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import refold  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--manipulation", default="-1 -1 -1 1 1.4 0",
                        help='"U1 V1 U2 V2 DX DY" (docs/conventions.md)')
    parser.add_argument("--material", default="default",
                        help="default | tshirt | sweater | swimsuit")
    parser.add_argument("--out", default="fold.png", help="PNG to write")
    args = parser.parse_args()

    run = refold.Simulator(material=args.material).run(args.manipulation)
    positions, hands = run["positions"], run["hands"]
    shown = {"start": 0, "halfway": run["motion_frames"] // 2, "settled": len(positions) - 1}

    fig = plt.figure(figsize=(12, 4.2))
    for k, (name, frame) in enumerate(shown.items()):
        ax = fig.add_subplot(1, 3, k + 1, projection="3d")
        grid = positions[frame].reshape(32, 32, 3)
        ax.plot_surface(grid[..., 0], grid[..., 1], grid[..., 2], cmap="viridis",
                        linewidth=0, antialiased=True)
        for hand in range(2):
            path = hands[:run["motion_frames"] + 1, hand]
            path = path[np.isfinite(path).all(axis=1)]
            if len(path):
                ax.plot(path[:, 0], path[:, 1], path[:, 2], color="crimson", linewidth=1)
        ax.set_title(f"{name} (frame {frame})")
        ax.set_xlim(-0.2, 0.2)
        ax.set_ylim(-0.2, 0.2)
        ax.set_zlim(0, 0.12)
        ax.set_zticks([0, 0.05, 0.1])
        ax.set_box_aspect((1, 1, 0.3))
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.suptitle(f"refold sim --manipulation \"{args.manipulation}\" --material {args.material}")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    iou = refold.iou(positions[-1], refold.flat_cloth())
    print(f"{len(positions)} frames; final mesh IoU with the flat cloth {iou:.3f}; wrote {args.out}")


if __name__ == "__main__":
    main()
