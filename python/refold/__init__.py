"""refold from Python: the cloth simulator, the simulated RGBD camera, shape estimation (VtM),
shape prediction and the online correction, with NumPy arrays in and out (docs/python.md).

Meshes are (1024, 3) float32 arrays in meters, world frame, vertex 32 i + j of the 32 x 32
grid; clouds (N, 3); images (H, W, 3) uint8 RGB and (H, W) uint16 depth. Bad input raises
ValueError (a missing model folder FileNotFoundError) with the message the CLI prints.
"""

from ._refold import (Camera, Corrector, Dataset, Estimator, Manipulation, Predictor,
                      PredictorExamples, SimulatedCamera, Simulator, VtmSamples, __version__,
                      calibrate, flat_cloth, iou, outcome_error, perceive, plan_trajectory,
                      random_manipulation, read_mesh, read_rgbd, refine, table_motions,
                      vertex_error, voxelize, write_mesh)
from .env import FoldEnv

__all__ = ["Camera", "Corrector", "Dataset", "Estimator", "FoldEnv", "Manipulation", "Predictor",
           "PredictorExamples", "SimulatedCamera", "Simulator", "VtmSamples", "__version__",
           "calibrate", "flat_cloth", "iou", "outcome_error", "perceive", "plan_trajectory",
           "random_manipulation", "read_mesh", "read_rgbd", "refine", "table_motions",
           "vertex_error", "voxelize", "write_mesh"]
