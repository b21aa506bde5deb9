"""Estimate the cloth's mesh from an RGBD frame on disk with the VtM net: segmentation,
back-projection, voxels, the net and the refinement (paper §IV), as `refold estimate --color
--depth --camera` does.

The frame is a folder with color.png (8-bit RGB), depth.png (16-bit, the camera's depth units)
and camera.json (intrinsics and the camera-to-world pose), as `refold render-rgbd` writes it;
a robot's own camera frames saved the same way work too. For example:

    build/refold sim --manipulation "-1 -1 -1 1 1.4 0" --out /tmp/fold
    build/refold render-rgbd --mesh /tmp/fold/final.ply --out /tmp/frame
    PYTHONPATH=build/python /usr/bin/python3 examples/estimate_rgbd.py /tmp/frame \
        --model models/vtm --out /tmp/estimate.ply --truth /tmp/fold/final.ply

Prints the timings and, with --truth, the estimate's mean vertex error (cloth lengths, the
minimum over the grid's 8 labelings, Table I's metric).
"""

import argparse

import refold


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("frame", help="folder with color.png, depth.png, camera.json")
    parser.add_argument("--model", default="models/vtm", help="VtM model folder")
    parser.add_argument("--out", required=True, help="mesh PLY to write (world frame, meters)")
    parser.add_argument("--truth", help="the true mesh (PLY), to print the estimate's error")
    args = parser.parse_args()

    color, depth, camera = refold.read_rgbd(args.frame)
    estimator = refold.Estimator.load(args.model)
    estimate = estimator.from_rgbd(color, depth, camera)
    refold.write_mesh(args.out, estimate["mesh"])
    line = (f"{estimate['input_points']} points; estimation {estimate['estimation_ms']:.1f} ms, "
            f"refinement {estimate['refinement_ms']:.1f} ms; wrote {args.out}")
    if args.truth:
        error = refold.vertex_error(refold.read_mesh(args.truth), estimate["mesh"])
        line += f"; error {error:.4f} cloth lengths"
    print(line)


if __name__ == "__main__":
    main()
