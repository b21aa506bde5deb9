#pragma once
// The online tracker (paper §IV-B, §VII-D): refines each new probabilistic estimate of a frame
// sequence, warm-started from the previous frame's result unless that result's mean vertex
// distance to the new mu exceeds `restart_distance` cloth lengths, and relabels each estimate
// among the 8 symmetries of the square so that vertex labels stay stable through a manipulation:
// the labeling closest to the previous result (and to known gripper positions) is chosen.
//
// Frames: each estimate comes in its own VtM frame (centred on its input cloud); the tracker keeps
// the previous result in the world frame and moves it into each new frame.

#include <optional>
#include <vector>

#include "core/normalize.h"
#include "estimate/gaussian_mesh.h"
#include "estimate/refine.h"

namespace refold::estimate {

struct TrackerOptions {
  RefineOptions refine;            ///< refinement of every frame
  bool refine_enabled = true;      ///< false: the result is the aligned mu (no refinement)
  double restart_distance = 0.1;   ///< cloth lengths: warm start only below this (paper: 0.1)
  bool align = true;               ///< choose the labeling nearest to the previous result
  /// Before warm-starting, move the previous result rigidly (rotation about z, translation in
  /// x, y) onto the new mu by least squares. Sign descent cannot follow in-plane rigid motions
  /// against the stiff springs (docs/estimation.md), so without this a turning or sliding cloth
  /// freezes in its old pose until the restart threshold is crossed.
  bool rigid_warm_start = true;
  /// When warm-started, also refine from mu and keep the result of lower loss: sign descent
  /// from a stale previous result stops in that result's basin (docs/estimation.md).
  bool cold_start_too = true;
  double gripper_weight = 1.0;     ///< weight of the gripper term in the labeling cost
  void Validate() const;
};

/// A gripper known to hold vertex `vertex` (in the tracker's labeling) at `position` (world, m).
struct GripperHint {
  int vertex = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

struct TrackResult {
  Points mesh_world;        ///< refined mesh, world frame, meters, tracker labeling
  Points mesh;              ///< the same in the estimate's normalized frame
  GaussianMesh estimate;    ///< the net's estimate relabeled into the tracker labeling
  NormFrame frame;          ///< the estimate's VtM frame
  int symmetry = 0;         ///< labeling k applied: estimate = ApplySymmetry(net output, k)
  bool warm_started = false;      ///< refinement started from the previous result
  /// warm-started, but the refinement from mu reached the lower loss and is the result
  bool cold_start_chosen = false;
  /// mean vertex distance, cloth lengths, between the previous result (rigidly fitted when
  /// rigid_warm_start) and the aligned mu; -1 without a previous result
  double previous_distance = -1;
  RefineSummary refine;     ///< summary of the frame's refinement (iterations 0 when disabled)
};

class Tracker {
 public:
  explicit Tracker(const TrackerOptions& options = {});

  /// Forgets the previous frame; with `reference` (world mesh, e.g. the known initial flat cloth)
  /// the next frame is aligned to it (but not warm-started from it).
  void Reset(const std::optional<Points>& reference = std::nullopt);

  /// Processes one frame: `estimate` in the normalized frame `frame`. Throws InputError on a
  /// malformed estimate or a gripper hint with a bad vertex index.
  TrackResult Update(const GaussianMesh& estimate, const NormFrame& frame,
                     const std::vector<GripperHint>& grippers = {});

  /// The labeling k of the 8 minimizing the cost of ApplySymmetry(mu, k) against `previous`
  /// (normalized, may be empty) and the grippers (normalized positions); 0 when neither is given.
  int ChooseSymmetry(const Points& mu, const Points* previous,
                     const std::vector<std::pair<int, Eigen::Vector3f>>& grippers) const;

  /// `from` moved by the rotation about z and the XY translation that best fit it to `to`
  /// (least squares over corresponding vertices); z is unchanged.
  static Points RigidFitXY(const Points& from, const Points& to);

  /// The previous result (world frame), if any.
  const std::optional<Points>& previous() const { return previous_world_; }
  const TrackerOptions& options() const { return options_; }

 private:
  TrackerOptions options_;
  Refiner refiner_;
  std::optional<Points> previous_world_;   // last result
  bool previous_is_reference_ = false;     // set by Reset(reference): align only
};

}  // namespace refold::estimate
