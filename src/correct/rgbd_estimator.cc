#include "correct/rgbd_estimator.h"

#include <limits>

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
  for (int h = 0; h < 2; ++h) {
    if (!state.holding(h)) continue;
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (int v = 0; v < kVertices; ++v) {
      const double d = (e.mesh.row(v).cast<double>().transpose() - state.hands[h]).squaredNorm();
      if (d < best_d && (h == 0 || v != e.grasped[0])) {
        best_d = d;
        best = v;
      }
    }
    e.grasped[h] = best;
  }
  e.truth_error = MeanVertexError(truth, e.mesh);
  return e;
}

}  // namespace refold::correct
