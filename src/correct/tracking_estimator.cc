#include "correct/tracking_estimator.h"

#include "core/metrics.h"
#include "sim/step.h"

namespace refold::correct {

ModelTrackingEstimator::ModelTrackingEstimator(Model model, uint64_t seed,
                                               const estimate::PointFitOptions& fit)
    : model_(std::move(model)), pipeline_(nullptr, seed), fit_(fit) {
  fit_.Validate();
}

void ModelTrackingEstimator::Begin(const Points& start_mesh) {
  start_ = start_mesh;
  pipeline_.Reset(start_mesh);
  twin_.reset();
  executed_.clear();
  stepped_ = 0;
}

ShapeEstimate ModelTrackingEstimator::Estimate(const Model& /*world*/, const State& state) {
  if (!twin_) twin_ = StateFromMesh(model_, start_);
  State& twin = *twin_;
  // the robot knows where its grippers are: a hand that closed since the last check holds the
  // twin's vertex nearest to it
  for (int h = 0; h < 2; ++h) {
    if (state.holding(h) && !twin.holding(h)) {
      Grasp(model_, &twin, h,
            NearestMeshVertex(twin.Positions(), state.hands[h], twin.grasped[1 - h]));
    }
  }
  for (; stepped_ < executed_.size(); ++stepped_) {
    StepFrame(model_, &twin, executed_[stepped_], Eigen::Vector2d::Zero());
  }
  const Points prior = twin.Positions();
  std::vector<Eigen::Vector3d> grippers;
  std::vector<estimate::Pin> pins;
  for (int h = 0; h < 2; ++h) {
    if (!state.holding(h)) continue;
    grippers.push_back(state.hands[h]);
    pins.push_back({twin.grasped[h], state.hands[h]});
  }
  const Points truth = state.Positions();
  const Points observed = pipeline_.Observe(truth, grippers);
  ShapeEstimate e;
  e.sensor_s = pipeline_.last_render_s();
  if (observed.rows() < 20) {
    e.mesh = prior;  // nothing in view: the model alone
  } else {
    e.mesh = estimate::FitToPoints(
                 prior, observed, pins,
                 [&](const Points& mesh) { return pipeline_.SyntheticView(mesh, grippers); }, fit_)
                 .mesh;
  }
  for (int v = 0; v < kVertices; ++v) {  // the twin goes on from the estimate, at its velocities
    twin.x[v] = e.mesh(v, 0);
    twin.y[v] = e.mesh(v, 1);
    twin.z[v] = e.mesh(v, 2);
  }
  e.grasped = twin.grasped;
  e.truth_error = MeanVertexError(truth, e.mesh);
  return e;
}

}  // namespace refold::correct
