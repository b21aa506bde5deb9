#include "correct/rgbd_estimator.h"

#include "core/metrics.h"

namespace refold::correct {

RgbdEstimator::RgbdEstimator(const estimate::VtmModel* vtm, uint64_t seed)
    : pipeline_(vtm, seed) {}

void RgbdEstimator::Begin(const Points& start_mesh) { pipeline_.Reset(start_mesh); }

ShapeEstimate RgbdEstimator::Estimate(const Model& model, const State& state) {
  std::vector<std::pair<int, Eigen::Vector3d>> held;
  for (int h = 0; h < 2; ++h) {
    if (state.holding(h)) held.emplace_back(state.grasped[h], state.hands[h]);
  }
  const Points truth = state.Positions();
  ShapeEstimate e;
  e.mesh = pipeline_.Estimate(truth, held);
  e.sensor_s = pipeline_.last_render_s();
  for (int h = 0; h < 2; ++h) {
    // hand 1 cannot hold the vertex hand 0 holds
    if (state.holding(h)) {
      e.grasped[h] = NearestMeshVertex(e.mesh, state.hands[h], h == 0 ? -1 : e.grasped[0]);
    }
  }
  e.truth_error = MeanVertexError(truth, e.mesh);
  return e;
}

}  // namespace refold::correct
