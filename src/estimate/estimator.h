#pragma once
// The online shape estimator (paper §IV, Fig. 2): world point cloud (or RGBD frame) in, refined
// 32x32 mesh in the world frame out. Per frame: VtM frame + voxels (perception MakeVoxelInput),
// the VtM net, then the tracker (labeling alignment, warm-started refinement). This is what the
// online controller calls every estimation frame.

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "estimate/tracker.h"
#include "estimate/vtm.h"
#include "perception/camera.h"
#include "perception/segment.h"
#include "perception/voxel_input.h"

namespace refold::estimate {

struct EstimatorOptions {
  TrackerOptions tracker;           ///< alignment, warm start, refinement
  perception::SegmentOptions segment;           ///< RGBD input: cloth segmentation
  perception::BackProjectOptions back_project;  ///< RGBD input: masked depth -> world points
  void Validate() const;
};

struct Estimate {
  Points mesh;                   ///< refined mesh, world frame, meters, tracker labeling
  GaussianMesh net;              ///< the net's output (normalized frame, net labeling)
  TrackResult track;             ///< aligned estimate, frame, refinement summary, warm start
  int input_points = 0;          ///< points of the cloud
  int dropped_points = 0;        ///< points outside the voxel workspace
  int occupied_voxels = 0;
  double estimation_ms = 0;      ///< voxelization + VtM forward
  double refinement_ms = 0;      ///< tracker (alignment + refinement)
  /// mu and sigma in the world frame, tracker labeling: mu in meters, sigma in m^2.
  Points MuWorld() const;
  Points SigmaWorld() const;
};

/// The net's output in the grid's canonical frame turned back into the normalized frame.
GaussianMesh FromCanonical(const GaussianMesh& canonical,
                           const perception::CanonicalHeading& heading);

/// The hint inputs (VtmConfig::hint_inputs) of a grid voxelized in `frame` turned by `heading`:
/// the table origin (world 0, 0, where every sequence's flat cloth starts) and the first two
/// held vertices at their world positions.
perception::VtmHints HintsInGrid(const NormFrame& frame,
                                 const perception::CanonicalHeading& heading,
                                 const std::vector<GripperHint>& held);

class Estimator {
 public:
  Estimator(VtmModel model, const EstimatorOptions& options = {});
  /// Loads MODEL_DIR (VtmModel::Load) and applies the program's threading policy.
  static Estimator Load(const std::string& model_dir, const EstimatorOptions& options = {});

  /// Forgets the previous frame (a new manipulation sequence); `reference` (world) fixes the
  /// labeling of the next frame, e.g. the known flat initial cloth.
  void Reset(const std::optional<Points>& reference = std::nullopt);

  /// One frame from a world point cloud (meters). `grippers`: known grasped vertices (tracker
  /// labeling) and their world positions. InputError on an empty or non-finite cloud, or one
  /// with no point inside the workspace.
  Estimate FromPoints(const Points& world_points, const std::vector<GripperHint>& grippers = {});
  /// One frame from a voxel grid in the normalized frame `frame` turned by `heading` (the grid's
  /// CanonicalHeading, as MakeVoxelInput or SynthesizeTrainingInput return it; the identity for
  /// models without canonical_heading).
  /// A net with hint inputs gets `hints`, or when none are given HintsInGrid of `grippers`.
  Estimate FromVoxels(const VoxelGrid& voxels, const NormFrame& frame,
                      const std::vector<GripperHint>& grippers = {},
                      const perception::CanonicalHeading& heading = {},
                      const perception::VtmHints* hints = nullptr);
  /// One registered RGBD frame: segmentation (tracked from the previous mask), back-projection,
  /// then FromPoints. `gripper_positions` (world) are excluded from the cloth with their arms.
  Estimate FromRgbd(const cv::Mat& color, const cv::Mat& depth, const perception::Camera& camera,
                    const std::vector<GripperHint>& grippers = {},
                    const std::vector<Eigen::Vector3d>& gripper_positions = {});

  const VtmModel& model() const { return model_; }
  const Tracker& tracker() const { return tracker_; }
  const cv::Mat& last_mask() const { return mask_; }

 private:
  VtmModel model_;
  EstimatorOptions options_;
  Tracker tracker_;
  cv::Mat mask_;  // previous RGBD segmentation
};

}  // namespace refold::estimate
