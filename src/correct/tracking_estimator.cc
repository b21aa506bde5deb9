#include "correct/tracking_estimator.h"

#include "core/metrics.h"
#include "sim/step.h"

namespace refold::correct {

ModelTrackingEstimator::ModelTrackingEstimator(sim::Model model,
                                               const estimate::PointFitOptions& fit)
    : model_(std::move(model)), pipeline_(nullptr), fit_(fit) {
  fit_.Validate();
}

void ModelTrackingEstimator::Begin(const Points& start_mesh) {
  start_ = start_mesh;
  pipeline_.Reset(start_mesh);
  twin_.reset();
  executed_.clear();
  stepped_ = 0;
}

ShapeEstimate ModelTrackingEstimator::Estimate(const Observation& seen) {
  const estimate::CameraFrame& frame = CameraFrameOf(seen, "ModelTrackingEstimator");
  if (!twin_) twin_ = sim::StateFromMesh(model_, start_);
  sim::State& twin = *twin_;
  // the robot knows where its grippers are: a hand that closed since the last check holds the
  // twin's vertex nearest to it
  for (int h = 0; h < 2; ++h) {
    if (seen.hands[h].holding() && !twin.holding(h)) {
      sim::Grasp(model_, &twin, h,
                 NearestMeshVertex(twin.Positions(), seen.hands[h].gripper, twin.grasped[1 - h]));
    }
  }
  for (; stepped_ < executed_.size(); ++stepped_) {
    sim::StepFrame(model_, &twin, executed_[stepped_], Eigen::Vector2d::Zero());
  }
  const Points prior = twin.Positions();
  const std::vector<Eigen::Vector3d> grippers = seen.HeldGrippers();
  std::vector<estimate::Pin> pins;
  for (int h = 0; h < 2; ++h) {
    if (seen.hands[h].holding()) pins.push_back({twin.grasped[h], seen.hands[h].gripper});
  }
  const Points observed = pipeline_.Perceive(frame, grippers);
  ShapeEstimate e;
  if (observed.rows() < 20) {
    e.mesh = prior;  // nothing in view: the model alone
    e.model_only = true;
  } else {
    const estimate::PointFitResult fit = estimate::FitToPoints(
        prior, observed, pins,
        [&](const Points& mesh) { return pipeline_.SyntheticView(mesh, grippers); }, fit_);
    e.mesh = fit.mesh;
    e.model_only = fit.kept_prior;
    e.observed = observed;
  }
  for (int v = 0; v < kVertices; ++v) {  // the twin goes on from the estimate, at its velocities
    twin.x[v] = e.mesh(v, 0);
    twin.y[v] = e.mesh(v, 1);
    twin.z[v] = e.mesh(v, 2);
  }
  e.grasped = twin.grasped;
  return e;
}

}  // namespace refold::correct
