#include "correct/rgbd_estimator.h"

#include "core/metrics.h"

namespace refold::correct {

RgbdEstimator::RgbdEstimator(const estimate::VtmModel* vtm) : pipeline_(vtm) {}

void RgbdEstimator::Begin(const Points& start_mesh) { pipeline_.Reset(start_mesh); }

ShapeEstimate RgbdEstimator::Estimate(const Observation& seen) {
  const estimate::CameraFrame& frame = CameraFrameOf(seen, "RgbdEstimator");
  std::vector<std::pair<int, Eigen::Vector3d>> held;
  for (const HandState& h : seen.hands) {
    if (h.holding()) held.emplace_back(h.grasped, h.gripper);
  }
  ShapeEstimate e;
  e.mesh = pipeline_.Estimate(frame, held);
  for (int h = 0; h < 2; ++h) {
    // hand 1 cannot hold the vertex hand 0 holds
    if (seen.hands[h].holding()) {
      e.grasped[h] = NearestMeshVertex(e.mesh, seen.hands[h].gripper, h == 0 ? -1 : e.grasped[0]);
    }
  }
  return e;
}

}  // namespace refold::correct
