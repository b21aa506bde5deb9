#pragma once
// The simulated camera and the perception half of the `rgbd` and `rgbd-model` estimate paths
// (correct/rgbd_estimator.h, correct/tracking_estimator.h): a noisy synthetic RGBD frame of a
// mesh, its segmentation, back-projection and, for `rgbd`, the VtM net and the tracker. Its
// interface names no perception or simulator type: perception's `refold::Material` (scene.h,
// an enum of pixel classes) and the simulator's `refold::Material` (sim/model.h, a cloth
// material) cannot be seen by one translation unit, so the simulator's users include this
// header and its .cc includes perception.

#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "core/grid.h"
#include "estimate/vtm.h"

namespace refold::estimate {

class RgbdPipeline {
 public:
  /// `vtm` may be null when only Observe and SyntheticView are used.
  RgbdPipeline(const VtmModel* vtm, uint64_t seed);
  ~RgbdPipeline();
  /// A new manipulation: the tracker's labeling is aligned to `start_mesh` (world).
  void Reset(const Points& start_mesh);
  /// Renders `cloth` (world mesh) with grippers holding `held` (vertex, world position) as a
  /// noisy synthetic RGBD frame from the default camera, segments it (tracking the previous
  /// mask), back-projects, voxelizes, runs the VtM net and the tracker. Returns the refined mesh
  /// (world, tracker labeling). ComputeError when no cloth is in view and there is no previous
  /// result.
  Points Estimate(const Points& cloth, const std::vector<std::pair<int, Eigen::Vector3d>>& held);

  /// The perception half of Estimate: the world points (m) of the cloth in a noisy synthetic
  /// RGBD frame of `cloth` held at `grippers`, segmented (tracking the previous mask) and
  /// back-projected. Empty when no cloth is in view.
  Points Observe(const Points& cloth, const std::vector<Eigen::Vector3d>& grippers);
  /// What the camera would see of `mesh` held at `grippers`: its noise-free depth on its true
  /// silhouette, back-projected like Observe's (the model side of estimate/point_fit.h).
  Points SyntheticView(const Points& mesh, const std::vector<Eigen::Vector3d>& grippers) const;
  /// Wall time of the last Observe's (or Estimate's) rendering of the noisy frame, s: the
  /// simulated sensor's work, which a real camera does for free.
  double last_render_s() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace refold::estimate
