#include "correct/calibration.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <string>
#include <vector>

#include "core/metrics.h"
#include "sim/run.h"

namespace refold::correct {
namespace {

TEST(CalibratedPlanner, StartCalibrationRemovesThePredictorsErrorOnThePlan) {
  torch::manual_seed(1);
  predict::Predictor predictor(predict::PredictorConfig::Tiny());
  const Points start = FlatCloth();
  Points goal = FlatCloth();
  goal.col(0).array() += 0.05f;  // a goal the untrained net does not predict
  ShapeEstimate est;
  est.mesh = start;
  est.grasped = {0, -1};
  HandMotions plan(30), other(30);
  for (int f = 0; f < 30; ++f) {
    for (int h = 0; h < 2; ++h) plan[f][h].setZero();
    if (f < 20) plan[f][0] = Eigen::Vector3d(0.002, 0, 0.001);
    other[f] = plan[f];
    if (f < 20) other[f][0].y() += 0.003;
  }
  NetPlanner raw(&predictor, OptimizerOptions{}), inner(&predictor, OptimizerOptions{});
  CalibratedPlanner calibrated(&inner, Calibration::kStart);
  raw.Begin(start, goal);
  calibrated.Begin(start, goal);
  const Points r0 = raw.PredictOutcome(est, plan), c0 = calibrated.PredictOutcome(est, plan);
  EXPECT_GT(NormalizedMse(r0, goal), 1e-4);                 // the raw net misses the goal
  EXPECT_LT(NormalizedMse(c0, goal), 1e-10);                // its miss on the plan is the offset
  const Points r1 = raw.PredictOutcome(est, other), c1 = calibrated.PredictOutcome(est, other);
  EXPECT_GT((r1 - r0).cwiseAbs().maxCoeff(), 1e-6);         // the motions matter
  EXPECT_LT(((c1 - r1) - (goal - r0)).cwiseAbs().maxCoeff(), 1e-6);  // same offset later
  calibrated.Begin(start, goal);                            // a new manipulation: new offset
  EXPECT_LT(NormalizedMse(calibrated.PredictOutcome(est, other), goal), 1e-10);
}

// Reference calibration: at each check the offset is the net's miss on the reference state of
// that frame, so a world that follows the reference is predicted to land on the reference
// outcome, and a world that differs from it by the difference of two raw predictions.
TEST(CalibratedPlanner, ReferenceCalibrationRemovesThePredictorsErrorAtEachFrame) {
  torch::manual_seed(1);
  auto config = predict::PredictorConfig::Tiny();
  config.motion_scale = 300;
  predict::Predictor predictor(config);
  const Points start = FlatCloth();
  HandMotions plan(30);
  for (int f = 0; f < 30; ++f) {
    for (int h = 0; h < 2; ++h) plan[f][h].setZero();
    if (f < 20) plan[f][0] = Eigen::Vector3d(0.002, 0, 0.001);
  }
  Reference ref;
  ref.grasped = {0, -1};
  ref.total_frames = 30;
  ref.motions = plan;
  ref.outcome = FlatCloth();
  ref.outcome.col(0).array() += 0.05f;
  for (int f = 0; f < 20; f += 10) {
    Points s = FlatCloth();
    s.col(2).array() += 0.001f * f;  // the reference state differs frame by frame
    ref.states[f] = s;
  }
  const Points goal = ref.outcome;
  NetPlanner raw(&predictor, OptimizerOptions{}), inner(&predictor, OptimizerOptions{});
  CalibratedPlanner planner(&inner, Calibration::kReference);
  ShapeEstimate est;
  est.mesh = start;
  est.grasped = ref.grasped;
  planner.Begin(start, goal);
  EXPECT_THROWS_MESSAGE(planner.PredictOutcome(est, plan), std::logic_error,
                        "CalibratedPlanner: kReference without SetReference");
  planner.SetReference(ref);
  planner.Begin(start, goal);
  raw.Begin(start, goal);
  for (int f : {0, 10}) {
    const HandMotions left(plan.begin() + f, plan.end());
    ShapeEstimate on_track;
    on_track.mesh = ref.states[f];
    on_track.grasped = ref.grasped;
    EXPECT_GT(NormalizedMse(raw.PredictOutcome(on_track, left), goal), 1e-4) << f;
    EXPECT_LT(NormalizedMse(planner.PredictOutcome(on_track, left), goal), 1e-10) << f;
    ShapeEstimate off_track = on_track;
    off_track.mesh.col(1).array() += 0.01f;
    const Points expected = goal + raw.PredictOutcome(off_track, left) -
                            raw.PredictOutcome(on_track, left);
    EXPECT_LT((planner.PredictOutcome(off_track, left) - expected).cwiseAbs().maxCoeff(), 1e-5)
        << f;
  }
  const HandMotions at5(plan.begin() + 5, plan.end());
  EXPECT_THROWS_MESSAGE(planner.PredictOutcome(est, at5), std::logic_error,
                        "CalibratedPlanner: the reference has no state at frame 5");
}

// An estimator with a known error: the mesh, moved 1 cm along x.
class ShiftedEstimator : public Estimator {
 public:
  ShapeEstimate Estimate(const Observation& seen) override {
    ShapeEstimate e = sim_.Estimate(seen);
    e.mesh.col(0).array() += 0.01f;
    ++calls;
    return e;
  }
  int calls = 0;

 private:
  SimEstimator sim_;
};

// The sensed reference is the simulated one as the estimator sees it: at every check frame the
// estimate of the same state (here the state moved by the estimator's known error), and the
// same true outcome, motions and grasps.
TEST(SenseReference, HoldsTheEstimatesOfTheSimulatedReferenceAtEveryCheck) {
  const sim::Model model = sim::BuildModel();
  const Points start = FlatCloth();
  const manip::Manipulation m = manip::Manipulation::Parse("1 1 nan nan -0.3 0");
  ControllerOptions o;
  o.check_interval = 10;
  const Reference simulated = SimulateReference(model, start, m, o);
  MeshSensor sensor;
  ShiftedEstimator est;
  const Reference sensed = SenseReference(model, start, m, o, &sensor, &est);
  EXPECT_EQ(sensed.total_frames, simulated.total_frames);
  EXPECT_EQ(sensed.grasped, simulated.grasped);
  ASSERT_EQ(sensed.motions.size(), simulated.motions.size());
  EXPECT_LT((sensed.outcome - simulated.outcome).cwiseAbs().maxCoeff(), 1e-7);
  ASSERT_FALSE(sensed.states.empty());
  EXPECT_EQ(static_cast<int>(sensed.states.size()), est.calls);
  for (const auto& [frame, mesh] : sensed.states) {
    EXPECT_EQ(frame % o.check_interval, 0) << frame;
    const auto it = simulated.states.find(frame);
    ASSERT_NE(it, simulated.states.end()) << frame;
    Points want = it->second;
    want.col(0).array() += 0.01f;
    EXPECT_LT((mesh - want).cwiseAbs().maxCoeff(), 1e-6) << frame;
  }
  EXPECT_THROWS_MESSAGE(SenseReference(model, start, m, o, nullptr, &est), std::invalid_argument,
                        "SenseReference: needs a sensor and an estimator");
}

// A correction aims at goal + offset: the inner planner is asked for the goal its own bias
// says the plan reaches.
class RecordingPlanner : public Planner {
 public:
  Points bias;
  Points asked;
  std::vector<std::string> calls;
  void Begin(const Points&, const Points&) override { calls.push_back("begin"); }
  void Observe(const ShapeEstimate&, const HandMotions&) override { calls.push_back("observe"); }
  Points PredictOutcome(const ShapeEstimate& now, const HandMotions&) override {
    calls.push_back("predict");
    return now.mesh + bias;
  }
  CorrectionSummary Correct(const ShapeEstimate&, const Points& goal, int,
                            HandMotions*) override {
    calls.push_back("correct");
    asked = goal;
    return {};
  }
  void Prepare(const ShapeEstimate&, const Points& goal, int, const HandMotions&) override {
    calls.push_back("prepare");
    asked = goal;
  }
};

// Every call of the Planner interface reaches the inner planner, once.
TEST(CalibratedPlanner, PassesEveryCallOn) {
  RecordingPlanner inner;
  inner.bias = Points::Zero(kVertices, 3);
  ShapeEstimate est;
  est.mesh = FlatCloth();
  HandMotions motions(5);
  for (auto& row : motions) row = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  CalibratedPlanner planner(&inner, Calibration::kOff);
  planner.Begin(est.mesh, est.mesh);
  planner.Observe(est, motions);
  planner.PredictOutcome(est, motions);
  planner.Correct(est, est.mesh, 5, &motions);
  planner.Prepare(est, est.mesh, 5, motions);
  EXPECT_EQ(inner.calls,
            (std::vector<std::string>{"begin", "observe", "predict", "correct", "prepare"}));
}

TEST(CalibratedPlanner, CorrectionsAimAtTheGoalPlusTheOffset) {
  RecordingPlanner inner;
  inner.bias = Points::Constant(kVertices, 3, 0.01f);
  ShapeEstimate est;
  est.mesh = FlatCloth();
  const Points goal = FlatCloth();
  HandMotions motions(5);
  for (auto& row : motions) row = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (Calibration c : {Calibration::kOff, Calibration::kStart}) {
    CalibratedPlanner planner(&inner, c);
    planner.Begin(est.mesh, goal);
    const Points seen = planner.PredictOutcome(est, motions);
    planner.Correct(est, goal, 5, &motions);
    const Points want_seen = c == Calibration::kOff ? Points(goal + inner.bias) : goal;
    const Points want_asked = c == Calibration::kOff ? goal : Points(goal + inner.bias);
    EXPECT_LT((seen - want_seen).cwiseAbs().maxCoeff(), 1e-7) << ToString(c);
    EXPECT_LT((inner.asked - want_asked).cwiseAbs().maxCoeff(), 1e-7) << ToString(c);
  }
}

}  // namespace
}  // namespace refold::correct
