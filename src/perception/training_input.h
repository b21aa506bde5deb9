#pragma once
// Training-time input synthesis for the VtM net (paper §IV-A-3/4; docs/perception.md): from a
// ground-truth mesh in the world frame, the vertices visible from a camera placed like the
// hardware's (with a random offset, applied before centring), occluded by the cloth itself and by
// the hands and forearms; the noisy, duplicated point cloud; mirroring and rotation of input and
// target alike; tilt and z-shift of the input only; the 32^3 voxel grid. A pure, deterministic
// function of (mesh, grippers, seed, options); thread-safe.

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "core/grid.h"
#include "core/normalize.h"
#include "core/voxel.h"
#include "perception/scene.h"
#include "perception/voxel_input.h"

namespace refold::perception {

struct VisibilityOptions {
  /// Pixels per unit of tan(angle) of the visibility z-buffer (the Kinect's fx is ~417-452):
  /// a 24 cm cloth at 0.85 m covers ~120 buffer pixels. The buffer covers only the cloth's box.
  double focal = 450.0;
  /// Cap on the buffer's longer side (the focal shrinks for a cloth very near the camera).
  int max_side = 320;
  /// A vertex is visible when its pixel shows one of its own triangles, or a surface at most
  /// this much nearer (camera depth, meters).
  double tolerance = 0.0015;
  bool hand_occlusion = true;  ///< the hands and forearms occlude (given gripper positions)
  ArmGeometry arm;
  void Validate() const;
};

/// Per-vertex visibility (1 = visible) of a 32x32 grid mesh (world meters) seen from a camera
/// centre (world meters), occluded by the mesh itself and the hands at `grippers` (NaN entries
/// skipped).
std::vector<uint8_t> VisibleVertices(const Points& mesh,
                                     const std::vector<Eigen::Vector3d>& grippers,
                                     const Eigen::Vector3d& camera_centre,
                                     const VisibilityOptions& options = {});

struct TrainingInputOptions {
  /// The nominal camera centre, world meters (DefaultCamera(): opposite the robot at +x).
  Eigen::Vector3d camera_position = Eigen::Vector3d(-0.6, 0.0, 0.6);
  /// The camera centre is offset by U(-o, o) on each axis (meters) before visibility.
  Eigen::Vector3d camera_offset = Eigen::Vector3d(0.15, 0.15, 0.10);
  bool occlusion = true;  ///< false: every vertex is visible
  VisibilityOptions visibility;
  int duplicates = 4;            ///< copies of each visible vertex in the point cloud
  double noise_std = 0.01;       ///< Gaussian noise std per coordinate, normalized units
  double mirror_probability = 0.5;  ///< probability of mirroring on X (x -> -x)
  double rotation_max_deg = 180;    ///< rotation about Z drawn from U(-r, r) degrees
  double tilt_max_deg = 5;          ///< input tilt about X and about Y, U(-t, t) degrees
  double z_shift_max = 0.02;        ///< input z-shift U(0, s), normalized units
  /// Tilt about the cloud's XY centroid (at z = 0) instead of the origin, and lift the points
  /// the tilt puts under the table onto it (z = 0) instead of losing them: the real input keeps
  /// its whole footprint.
  bool keep_footprint = false;
  /// Voxelize in the canonical heading frame (CanonicalHeading::Of of the final points, input
  /// and target alike), turned further by U(-j, j) degrees.
  bool canonical_heading = false;
  double heading_jitter_deg = 10;
  void Validate() const;
};

struct TrainingInput {
  VoxelGrid voxels;      ///< the net's input (voxels.dropped: points outside the workspace)
  Points target;         ///< 1024 x 3 ground truth in the input's normalized frame
  Points input_points;   ///< the noisy, augmented cloud (normalized) that was voxelized
  std::vector<uint8_t> visible;  ///< per vertex, 1 = visible from the offset camera
  int visible_count = 0;
  /// The world -> normalized frame before mirroring and rotation (the VtmFrame of the visible
  /// vertices); with mirroring and rotation off, target == frame.ToNormalized(mesh).
  NormFrame frame;
  Eigen::Vector3d camera_centre = Eigen::Vector3d::Zero();  ///< after the offset, world m
  bool mirrored = false;
  double rotation_deg = 0, tilt_x_deg = 0, tilt_y_deg = 0, z_shift = 0;
  /// The turn into the grid's frame (identity unless canonical_heading): voxels and target are
  /// in heading.Apply of the frame above (after mirroring, rotation and re-centring).
  CanonicalHeading heading;
  /// The table origin's XY and each hand's gripper (NaN: none) in the grid's frame: carried
  /// through the same mirroring, rotation, re-centring and heading as the target, as
  /// MakeVtmHints takes them.
  Eigen::Vector2f origin = Eigen::Vector2f::Zero();
  std::array<Eigen::Vector3f, 2> grippers;
  /// The hint inputs of this sample, with the vertex each hand holds (-1: none).
  VtmHints Hints(const std::array<int, 2>& grasped) const;
};

/// One training sample. Random draws come in a fixed order whatever the options (camera offset,
/// mirror, rotation, tilt X, tilt Y, z-shift, heading jitter from stream 0 of `seed`; point noise
/// from stream 1),
/// so switching one augmentation off leaves the others' values unchanged. Centring happens after
/// mirroring and rotation, on the clean visible vertices, so tilt, z-shift and noise leave the
/// target untouched. With no visible vertex the voxel grid is empty and the target is centred on
/// the mesh. Throws InputError on a bad mesh, std::invalid_argument on bad options.
TrainingInput SynthesizeTrainingInput(const Points& mesh,
                                      const std::vector<Eigen::Vector3d>& grippers, uint64_t seed,
                                      const TrainingInputOptions& options = {});

/// x -> -x (about the origin of the normalized frame).
Points MirrorX(const Points& p);
/// Rotation about the z axis through the origin.
Points RotateZ(const Points& p, double radians);

}  // namespace refold::perception
