#include "correct/tracking_estimator.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <utility>

#include "core/metrics.h"
#include "core/test/expect_throws_message.h"
#include "correct/rgbd_estimator.h"
#include "sim/run.h"

namespace refold::correct {
namespace {

// Predicts the estimate as it is and never corrects: the controller only watches.
class Watcher : public Planner {
 public:
  Points PredictOutcome(const ShapeEstimate& now, const HandMotions&) override { return now.mesh; }
  CorrectionSummary Correct(const ShapeEstimate&, const Points&, int, HandMotions*) override {
    return {};
  }
};

const manip::Manipulation kFold = manip::Manipulation::Parse("1 1 nan nan -0.8 0");

// Fewer rounds than the default keep the test short; every fit that lowers the residual is
// taken (the gate has its own test below).
estimate::PointFitOptions QuickFit() {
  estimate::PointFitOptions o;
  o.rounds = 4;
  o.accept_ratio = 1;
  return o;
}

TEST(ModelTrackingEstimator, FollowsAPushedClothTheModelAloneLoses) {
  const sim::Model model = sim::BuildModel();
  const Points start = FlatCloth();
  ControllerOptions o;
  o.correct = false;
  o.keep_every = o.check_interval;
  const Disturbance push = DisturbanceFor(Scenario::kPush, kFold, start, o.arc);
  RgbdSensor camera(3);
  ModelTrackingEstimator estimator(model, QuickFit());
  Watcher watcher;
  const FoldResult world =
      RunFold(model, start, kFold, start, push, o, &camera, &estimator, &watcher);
  // the robot's model alone: the same motions, the table still
  const FoldResult alone = RunFold(model, start, kFold, start, {}, o, nullptr, nullptr, nullptr);
  ASSERT_GE(world.checks.size(), 4u);
  double worst_estimate = 0, worst_model = 0;
  for (const CheckRecord& c : world.checks) {
    const Points* seen = nullptr;
    for (const auto& [f, mesh] : alone.snapshots) {
      if (f == c.frame) seen = &mesh;
    }
    ASSERT_NE(seen, nullptr) << c.frame;
    Points truth;
    for (const auto& [f, mesh] : world.snapshots) {
      if (f == c.frame) truth = mesh;
    }
    worst_estimate = std::max(worst_estimate, c.estimate_error);
    worst_model = std::max(worst_model, MeanVertexError(*seen, truth));
  }
  EXPECT_GT(worst_model, 0.03);  // the push moved the cloth by more than 7 mm
  EXPECT_LT(worst_estimate, 0.4 * worst_model) << worst_estimate << " against " << worst_model;
}

// The mean and the worst estimate error over the checks of kFold, watched, not corrected.
std::pair<double, double> EstimateErrors(const Disturbance& d, double accept_ratio) {
  const sim::Model model = sim::BuildModel();
  ControllerOptions o;
  o.correct = false;
  estimate::PointFitOptions fit = QuickFit();
  fit.accept_ratio = accept_ratio;
  RgbdSensor camera(3);
  ModelTrackingEstimator estimator(model, fit);
  Watcher watcher;
  const FoldResult r =
      RunFold(model, FlatCloth(), kFold, FlatCloth(), d, o, &camera, &estimator, &watcher);
  double sum = 0, worst = 0;
  for (const CheckRecord& c : r.checks) sum += c.estimate_error, worst = std::max(worst, c.estimate_error);
  return {sum / r.checks.size(), worst};
}

TEST(ModelTrackingEstimator, AnAcceptRatioKeepsAnUndisturbedTwinOnTrackAndStillFollowsAPush) {
  // undisturbed, the twin replays the world exactly: fits to noisy points only add noise
  const double loose = EstimateErrors({}, 1.0).first, gated = EstimateErrors({}, 0.6).first;
  EXPECT_LT(gated, 0.5 * loose) << gated << " against " << loose;
  // pushed, the points say clearly that the cloth moved, and the fits are still taken
  ControllerOptions o;
  const Disturbance push = DisturbanceFor(Scenario::kPush, kFold, FlatCloth(), o.arc);
  const double pushed_worst = EstimateErrors(push, 0.6).second;
  const double unfitted_worst = EstimateErrors(push, 1e-9).second;  // no fit is ever taken
  EXPECT_LT(pushed_worst, 0.6 * unfitted_worst) << pushed_worst << " against " << unfitted_worst;
}

TEST(ModelTrackingEstimator, KeepsTheSimulatorsLabelsAndGrasps) {
  const sim::Model model = sim::BuildModel();
  const Points start = FlatCloth();
  RgbdSensor camera(5);
  ModelTrackingEstimator estimator(model, QuickFit());
  camera.Begin();
  estimator.Begin(start);
  sim::State s = sim::StateFromMesh(model, start);
  sim::Grasp(model, &s, 0, VertexIndex(31, 31));
  estimator.Executed({});
  const ShapeEstimate e = estimator.Estimate(camera.Observe(model, s));
  EXPECT_EQ(e.grasped[0], VertexIndex(31, 31));
  EXPECT_EQ(e.grasped[1], -1);
  // the flat cloth at rest, through sensor noise
  EXPECT_LT(MeanVertexError(s.Positions(), e.mesh), 0.01);
}

// An estimator gets what its sensor gives, and says so when it gets the wrong kind.
TEST(Sensor, EachEstimatorNamesTheObservationItNeeds) {
  const sim::Model model = sim::BuildModel();
  sim::State s = sim::StateFromMesh(model, FlatCloth());
  sim::Grasp(model, &s, 1, VertexIndex(0, 31));
  MeshSensor mesh;
  RgbdSensor camera(1);
  const Observation exact = mesh.Observe(model, s), frame = camera.Observe(model, s);
  EXPECT_EQ(exact.mesh, s.Positions());
  EXPECT_EQ(exact.camera, nullptr);
  EXPECT_EQ(frame.mesh.rows(), 0);
  ASSERT_NE(frame.camera, nullptr);
  for (const Observation* o : {&exact, &frame}) {
    EXPECT_FALSE(o->hands[0].holding());
    EXPECT_EQ(o->hands[1].grasped, VertexIndex(0, 31));
    EXPECT_EQ(o->hands[1].gripper, s.hands[1]);
    ASSERT_EQ(o->HeldGrippers().size(), 1u);
  }
  SimEstimator sim;
  ModelTrackingEstimator tracking(model, QuickFit());
  tracking.Begin(FlatCloth());
  EXPECT_EQ(sim.Estimate(exact).mesh, s.Positions());
  EXPECT_THROWS_MESSAGE(sim.Estimate(frame), std::invalid_argument,
                        "SimEstimator: the observation has no mesh (it needs a MeshSensor)");
  EXPECT_THROWS_MESSAGE(
      tracking.Estimate(exact), std::invalid_argument,
      "ModelTrackingEstimator: the observation has no camera frame (it needs an RgbdSensor)");
}

}  // namespace
}  // namespace refold::correct
