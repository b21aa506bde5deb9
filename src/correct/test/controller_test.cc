#include "correct/controller.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/metrics.h"
#include "core/test/expect_throws_message.h"
#include "sim/run.h"

namespace refold::correct {
namespace {

// Predicts goal + offset with a scripted NormalizedMse per check; Correct records its calls and
// adds `shift` (world m per frame, hand 0, y) to every row it is given (settle rows included,
// which the controller must zero again). Its work takes time only on its simulated clock
// (durations in powers of two of a second, so that sums of them are exact).
class FakePlanner : public Planner {
 public:
  std::vector<double> errors;
  std::vector<int> corrected_at, free_frames;
  double shift = 0.0005;
  SimulatedClock clock;  // the clock RunFold reads (pass it)
  double correct_s = 0;  // how long a correction takes
  double predict_s = 0;  // how long a prediction takes
  bool skip = false;  // decline every correction (CorrectionSummary::skipped)
  Points goal;

  Points PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) override {
    const double e = calls_ < static_cast<int>(errors.size()) ? errors[calls_] : 0.0;
    ++calls_;
    clock.Advance(predict_s);
    Points p = goal;
    p.array() += static_cast<float>(std::sqrt(e) / kNormScale);
    return p;
  }
  CorrectionSummary Correct(const ShapeEstimate& now, const Points& g, int free,
                            HandMotions* motions) override {
    corrected_at.push_back(frame_of_call_.empty() ? -1 : 0);
    free_frames.push_back(free);
    clock.Advance(correct_s);
    // a skipping fake still scribbles, to show the controller ignores its motions
    for (auto& row : *motions) row[0].y() += shift;
    CorrectionSummary s;
    s.skipped = skip;
    s.iterations = skip ? 0 : 1;
    return s;
  }
  void Prepare(const ShapeEstimate&, const Points&, int free, const HandMotions&) override {
    prepared_free_frames.push_back(free);
  }
  std::vector<int> prepared_free_frames;
  void Declined() override { ++declined; }
  int declined = 0;  // corrections the controller's gate turned down

 private:
  int calls_ = 0;
  std::vector<int> frame_of_call_;
};

const manip::Manipulation kShort = manip::Manipulation::Parse("1 1 nan nan -0.3 0");

struct Scene {
  sim::Model model = sim::BuildModel();
  Points start = FlatCloth();
  Points goal = FlatCloth();
};

TEST(Controller, TriggerFiresExactlyWhenThePredictedErrorExceedsTheThreshold) {
  Scene s;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.shift = 0;
  planner.errors = {0.0029, 0.0031, 0.002, 0.02, 0.001, 0.0031, 0.0};
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.goal_frame = GoalFrame::kWorld;  // the fake's offsets count whole only there
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  ASSERT_GE(r.checks.size(), 2u);
  std::vector<int> want_free;
  for (size_t k = 0; k < r.checks.size(); ++k) {
    const auto& c = r.checks[k];
    EXPECT_EQ(c.frame, 10 * static_cast<int>(k));
    const double want = k < planner.errors.size() ? planner.errors[k] : 0.0;
    EXPECT_NEAR(c.predicted_mse, want, 1e-6) << k;
    EXPECT_EQ(c.triggered, want > 0.003) << k;
    EXPECT_EQ(c.corrected, want > 0.003) << k;
    if (want > 0.003) want_free.push_back(r.motion_frames - c.frame);
  }
  EXPECT_EQ(planner.free_frames, want_free);
  // checks only while the hands move, every 10 frames
  EXPECT_LT(r.checks.back().frame, r.motion_frames);
  EXPECT_GE(r.checks.back().frame + 10, r.motion_frames);
}

TEST(Controller, InTheClothFrameOnlyTheShapeTriggers) {
  // the fake prediction is the goal moved by the same amount along x, y and z: in the cloth
  // frame the XY part is no error, so the predicted MSE is a third of the world frame's
  Scene s;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.shift = 0;
  planner.errors = {0.006, 0.0093};
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.goal_frame = GoalFrame::kCloth;
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  ASSERT_GE(r.checks.size(), 2u);
  EXPECT_NEAR(r.checks[0].predicted_mse, 0.002, 1e-6);
  EXPECT_FALSE(r.checks[0].triggered);  // 0.006 in the world frame would have fired
  EXPECT_NEAR(r.checks[1].predicted_mse, 0.0031, 1e-6);
  EXPECT_TRUE(r.checks[1].corrected);
}

TEST(Controller, WithoutCorrectionItOnlyWatches) {
  Scene s;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.errors = {0.01, 0.01, 0.01};
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.correct = false;
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  EXPECT_TRUE(r.checks[0].triggered);
  EXPECT_FALSE(r.checks[0].corrected);
  EXPECT_TRUE(planner.free_frames.empty());
  EXPECT_EQ(r.corrections(), 0);
}

TEST(Controller, OpenLoopReplaysTheSimulatorsOwnRun) {
  Scene s;
  ControllerOptions o;
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, nullptr, nullptr, nullptr);
  sim::State state = sim::StateFromMesh(s.model, s.start);
  sim::RunManipulation(s.model, kShort, sim::RunOptions{}, &state, nullptr);
  EXPECT_EQ(MeanVertexError(r.outcome, state.Positions()), 0.0);
  EXPECT_EQ(r.total_frames, r.motion_frames + 40);
  EXPECT_TRUE(r.checks.empty());
}

// The audit's two open-loop rollouts are the outcome of the plan without the correction and
// the outcome of the run with it (one correction, at frame 10, so the state is mid-run).
TEST(Controller, AuditSimulatesTheOldAndTheNewRest) {
  Scene s;
  s.goal.col(0).array() += 0.01f;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.errors = {0.0, 0.01};
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.audit = true;
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  FoldResult open = RunFold(s.model, s.start, kShort, s.goal, {}, o, nullptr, nullptr, nullptr);
  ASSERT_GE(r.checks.size(), 2u);
  EXPECT_LT(r.checks[0].audit_error_old, 0);  // no correction, no audit
  ASSERT_TRUE(r.checks[1].corrected);
  auto error = [&](const Points& outcome) {
    return MeanVertexError(InGoalFrame(outcome, s.goal, o.goal_frame), s.goal);
  };
  EXPECT_EQ(r.checks[1].audit_error_old, error(open.outcome));
  EXPECT_EQ(r.checks[1].audit_error_new, error(r.outcome));
  EXPECT_NE(r.checks[1].audit_error_new, r.checks[1].audit_error_old);
}

TEST(Controller, CorrectedMotionsRunAndSettleFramesStayZero) {
  Scene s;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.errors = {0.01};  // one correction at frame 0
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  FoldResult open = RunFold(s.model, s.start, kShort, s.goal, {}, o, nullptr, nullptr, nullptr);
  ASSERT_EQ(r.executed.size(), open.executed.size());
  for (int f = 0; f < r.total_frames; ++f) {
    if (f < r.motion_frames) {
      EXPECT_NEAR(r.executed[f][0].y() - open.executed[f][0].y(), planner.shift, 1e-12) << f;
    } else {
      EXPECT_EQ(r.executed[f][0].norm(), 0.0) << f;
    }
    EXPECT_EQ(r.executed[f][1].norm(), 0.0) << f;  // hand 1 holds nothing
  }
  EXPECT_GT(MeanVertexError(r.outcome, open.outcome), 0.0);
}

TEST(Controller, ASkippedCorrectionLeavesThePlanAndCountsAsNone) {
  Scene s;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.skip = true;
  planner.correct_s = 0.0625;  // would delay a realtime correction by 2 frames of 0.04 s
  planner.errors = {0.01, 0.01};
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.realtime = true;
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  FoldResult open = RunFold(s.model, s.start, kShort, s.goal, {}, o, nullptr, nullptr, nullptr);
  ASSERT_GE(r.checks.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(r.checks[k].triggered);
    EXPECT_TRUE(r.checks[k].skipped);
    EXPECT_FALSE(r.checks[k].corrected);
    EXPECT_EQ(r.checks[k].late_frames, 0);
  }
  EXPECT_EQ(r.corrections(), 0);
  EXPECT_EQ(r.skipped(), 2);
  EXPECT_TRUE(r.correction_times().empty());
  EXPECT_TRUE(r.executed == open.executed);
  EXPECT_EQ(MeanVertexError(r.outcome, open.outcome), 0.0);
}

TEST(Controller, TheGateKeepsTheOldPlanWhereTheCorrectionIsPredictedToGainTooLittle) {
  Scene s;
  FakePlanner planner;
  planner.goal = s.goal;
  // the fake's predictions in call order: check 0, its correction's (5 % lower: gated), check
  // 1 at frame 10, its correction's (80 % lower: kept), then on target
  planner.errors = {0.01, 0.0095, 0.01, 0.002};
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.goal_frame = GoalFrame::kWorld;  // the fake's offsets count whole only there
  o.min_predicted_gain = 0.2;
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  FoldResult open = RunFold(s.model, s.start, kShort, s.goal, {}, o, nullptr, nullptr, nullptr);
  ASSERT_GE(r.checks.size(), 3u);
  const CheckRecord& turned_down = r.checks[0];
  EXPECT_TRUE(turned_down.triggered);
  EXPECT_TRUE(turned_down.gated);
  EXPECT_FALSE(turned_down.corrected);
  EXPECT_NEAR(turned_down.predicted_mse_after / turned_down.predicted_mse, 0.95, 1e-4);
  const CheckRecord& kept = r.checks[1];
  EXPECT_EQ(kept.frame, 10);
  EXPECT_TRUE(kept.corrected);
  EXPECT_FALSE(kept.gated);
  EXPECT_NEAR(kept.predicted_mse_after / kept.predicted_mse, 0.2, 1e-4);
  EXPECT_FALSE(r.checks[2].triggered);
  EXPECT_EQ(r.corrections(), 1);
  EXPECT_EQ(r.gated(), 1);
  EXPECT_EQ(planner.declined, 1);
  for (int f = 0; f < r.motion_frames; ++f) {  // the old plan until frame 10, then the new
    const double moved = r.executed[f][0].y() - open.executed[f][0].y();
    EXPECT_NEAR(moved, f < 10 ? 0.0 : planner.shift, 1e-12) << f;
  }
}

TEST(Controller, WithoutTheGateEveryCorrectionThatRanIsApplied) {
  Scene s;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.errors = {0.01};  // a correction at frame 0, no second prediction asked for
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.goal_frame = GoalFrame::kWorld;
  ASSERT_LT(o.min_predicted_gain, 0);  // off by default
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  ASSERT_FALSE(r.checks.empty());
  EXPECT_TRUE(r.checks[0].corrected);
  EXPECT_FALSE(r.checks[0].gated);
  EXPECT_EQ(r.gated(), 0);
  EXPECT_EQ(planner.declined, 0);
  o.min_predicted_gain = 1;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

// A realtime fold of kShort whose planner corrects at its second check (frame 10, while the
// hands move), seen through `sensor`.
FoldResult RealtimeCorrectionAtTen(const Scene& s, FakePlanner* planner, Sensor* sensor) {
  planner->goal = s.goal;
  planner->errors = {0.0, 0.01};
  ControllerOptions o;
  o.realtime = true;
  SimEstimator est;
  return RunFold(s.model, s.start, kShort, s.goal, {}, o, sensor, &est, planner, planner->clock);
}

TEST(Controller, RealtimeKeepsTheOldTrajectoryWhileCorrectingAndKeepsTheNewReleasePoint) {
  Scene s;
  FakePlanner planner;
  planner.correct_s = 0.125;  // 3.125 frames of 0.04 s -> 4 late frames
  MeshSensor sensor;
  SimEstimator est;
  FoldResult r = RealtimeCorrectionAtTen(s, &planner, &sensor);
  FoldResult open = RunFold(s.model, s.start, kShort, s.goal, {}, {}, nullptr, nullptr, nullptr);
  ASSERT_GE(r.checks.size(), 2u);
  ASSERT_TRUE(r.checks[1].corrected);
  const int late = r.checks[1].late_frames;
  EXPECT_EQ(late, 4);
  for (int f = 0; f < 10 + late; ++f) EXPECT_EQ(r.executed[f][0], open.executed[f][0]) << f;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_open = Eigen::Vector3d::Zero();
  for (int f = 0; f < r.motion_frames; ++f) {
    sum += r.executed[f][0];
    sum_open += open.executed[f][0];
  }
  EXPECT_NEAR(sum.y() - sum_open.y(), planner.shift * (r.motion_frames - 10), 1e-9);
  // no check runs while the correction is pending
  if (r.checks.size() > 2) {
    EXPECT_GE(r.checks[2].frame, 10 + late);
  }
}

// Before the first frame the robot has not started: it waits for the frame-0 check, and a
// planner may prepare there (only with realtime, only when that check did not correct).
TEST(Controller, RealtimeWaitsForTheFirstCheckAndPreparesThere) {
  Scene s;
  MeshSensor sensor;
  SimEstimator est;
  ControllerOptions o;
  o.realtime = true;
  FakePlanner corrects;
  corrects.goal = s.goal;
  corrects.errors = {0.01};
  corrects.correct_s = 0.125;  // would be 4 late frames later on
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &corrects,
                         corrects.clock);
  ASSERT_TRUE(r.checks[0].corrected);
  EXPECT_EQ(r.checks[0].late_frames, 0);
  EXPECT_TRUE(corrects.prepared_free_frames.empty());

  FakePlanner calm;
  calm.goal = s.goal;
  calm.errors = {0.0};
  r = RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &calm, calm.clock);
  ASSERT_FALSE(r.checks[0].triggered);
  EXPECT_EQ(calm.prepared_free_frames, std::vector<int>{r.motion_frames});

  FakePlanner waits;
  waits.goal = s.goal;
  o.realtime = false;
  RunFold(s.model, s.start, kShort, s.goal, {}, o, &sensor, &est, &waits, waits.clock);
  EXPECT_TRUE(waits.prepared_free_frames.empty());
}

// The world runs on through the whole check, not only through the correction: a slow
// prediction delays the new trajectory too.
TEST(Controller, RealtimeCountsTheChecksPredictionInTheDelay) {
  Scene s;
  FakePlanner planner;
  planner.predict_s = 0.125;  // 3.125 frames of 0.04 s; the correction itself is instant
  MeshSensor sensor;
  SimEstimator est;
  FoldResult r = RealtimeCorrectionAtTen(s, &planner, &sensor);
  ASSERT_GE(r.checks.size(), 2u);
  ASSERT_TRUE(r.checks[1].corrected);
  EXPECT_EQ(r.checks[1].predict_s, 0.125);
  EXPECT_EQ(r.checks[1].correction_s, 0.0);
  EXPECT_EQ(r.checks[1].late_frames, 4);
}

const manip::Manipulation kLongerDrag = manip::Manipulation::Parse("1 1 nan nan -0.5 0");

// kLongerDrag under `o`, with checks that each take 0.5 s (12.5 frames of 0.04 s) and never
// trigger.
FoldResult HalfSecondChecks(const Scene& s, const ControllerOptions& o) {
  FakePlanner planner;
  planner.goal = s.goal;
  planner.predict_s = 0.5;
  MeshSensor sensor;
  SimEstimator est;
  return RunFold(s.model, s.start, kLongerDrag, s.goal, {}, o, &sensor, &est, &planner,
                 planner.clock);
}

// A realtime check takes the robot's computer for its whole wall time, whether it corrects or
// not: the next one starts check_interval frames later or, when it took longer, once it is done.
TEST(Controller, RealtimeChecksWaitForTheLastOneToFinish) {
  Scene s;
  ControllerOptions o;
  o.realtime = true;
  FoldResult r = HalfSecondChecks(s, o);
  ASSERT_GE(r.checks.size(), 3u);
  EXPECT_EQ(r.checks[0].busy_frames, 0);  // the robot waits for the first one
  EXPECT_EQ(r.checks[1].frame, 10);
  for (size_t k = 1; k + 1 < r.checks.size(); ++k) {
    EXPECT_EQ(r.checks[k].busy_frames, 13) << k;
    EXPECT_EQ(r.checks[k + 1].frame - r.checks[k].frame, r.checks[k].busy_frames) << k;
  }
  // the world waiting: every check_interval frames
  FakePlanner waits;
  waits.goal = s.goal;
  MeshSensor sensor;
  SimEstimator est;
  o.realtime = false;
  r = RunFold(s.model, s.start, kLongerDrag, s.goal, {}, o, &sensor, &est, &waits, waits.clock);
  for (size_t k = 0; k < r.checks.size(); ++k) {
    EXPECT_EQ(r.checks[k].frame, 10 * static_cast<int>(k));
    EXPECT_EQ(r.checks[k].busy_frames, 0);
  }
}

// The diagnostic realtime_speedup divides each check's time: the same 0.5 s checks then keep
// the robot's computer busy half as many frames.
TEST(Controller, RealtimeSpeedupDividesEachChecksTime) {
  Scene s;
  ControllerOptions o;
  o.realtime = true;
  o.realtime_speedup = 2;
  FoldResult r = HalfSecondChecks(s, o);
  ASSERT_GE(r.checks.size(), 3u);
  for (size_t k = 1; k + 1 < r.checks.size(); ++k) {
    const CheckRecord& c = r.checks[k];
    EXPECT_EQ(c.estimate_s + c.predict_s + c.correction_s, 0.5) << k;
    EXPECT_EQ(c.busy_frames, 7) << k;  // ceil(0.25 s / 0.04 s)
    EXPECT_EQ(r.checks[k + 1].frame - c.frame, std::max(10, c.busy_frames)) << k;
  }
  o.realtime_speedup = 0;
  EXPECT_THROWS_MESSAGE(HalfSecondChecks(s, o), std::invalid_argument,
                        "ControllerOptions.realtime_speedup must be finite and > 0");
}

// With a cost model the measured times do not count: checks take check_cost_s, and those that
// correct correction_cost_s more, however long the (fake) work took.
TEST(Controller, ACheckCostModelReplacesTheMeasuredTimes) {
  Scene s;
  ControllerOptions o;
  o.realtime = true;
  o.check_cost_s = 0.2;
  o.correction_cost_s = 0.3;
  FakePlanner planner;
  planner.goal = s.goal;
  planner.predict_s = 0.5;  // measured, and ignored
  planner.correct_s = 2.0;
  planner.errors = {0, 0.01, 0, 0, 0, 0};  // the second check corrects
  MeshSensor sensor;
  SimEstimator est;
  FoldResult r = RunFold(s.model, s.start, kLongerDrag, s.goal, {}, o, &sensor, &est, &planner,
                         planner.clock);
  ASSERT_GE(r.checks.size(), 4u);
  EXPECT_FALSE(r.checks[0].corrected);
  EXPECT_TRUE(r.checks[1].corrected);
  EXPECT_EQ(r.checks[1].busy_frames, 13);  // ceil(0.5 s / 0.04 s)
  EXPECT_EQ(r.checks[1].late_frames, 13);
  for (size_t k = 2; k + 1 < r.checks.size(); ++k) {
    EXPECT_FALSE(r.checks[k].corrected) << k;
    EXPECT_EQ(r.checks[k].busy_frames, 5) << k;  // ceil(0.2 s / 0.04 s)
    EXPECT_EQ(r.checks[k + 1].frame - r.checks[k].frame, 10) << k;
  }
  o.realtime_speedup = 2;
  EXPECT_THROWS_MESSAGE(HalfSecondChecks(s, o), std::invalid_argument,
                        "ControllerOptions: check_cost_s replaces the measured times that "
                        "realtime_speedup divides; give one of them");
  o.realtime_speedup = 1;
  o.check_cost_s = -1;
  EXPECT_THROWS_MESSAGE(HalfSecondChecks(s, o), std::invalid_argument,
                        "ControllerOptions.correction_cost_s needs a check_cost_s >= 0");
}

// The simulated camera's rendering is the world's work, not the robot's: it is logged apart
// and does not delay a realtime correction.
TEST(Controller, TheSimulatedSensorsTimeIsNotTheRobots) {
  class SlowCamera : public MeshSensor {
   public:
    explicit SlowCamera(SimulatedClock* clock) : clock_(clock) {}
    Observation Observe(const sim::Model& world, const sim::State& state) override {
      clock_->Advance(0.25);  // "rendering"
      return MeshSensor::Observe(world, state);
    }

   private:
    SimulatedClock* clock_;
  };
  Scene s;
  FakePlanner planner;
  SlowCamera sensor(&planner.clock);
  FoldResult r = RealtimeCorrectionAtTen(s, &planner, &sensor);
  ASSERT_GE(r.checks.size(), 2u);
  ASSERT_TRUE(r.checks[1].corrected);
  EXPECT_EQ(r.checks[1].sensor_s, 0.25);
  EXPECT_EQ(r.checks[1].estimate_s, 0.0);
  EXPECT_EQ(r.checks[1].late_frames, 0);  // 0.25 s would be 7 frames
}

// The three stages of a check come together or not at all.
TEST(Controller, ASensorWithoutAPlannerIsRefused) {
  Scene s;
  MeshSensor sensor;
  SimEstimator est;
  EXPECT_THROWS_MESSAGE(
      RunFold(s.model, s.start, kShort, s.goal, {}, {}, &sensor, &est, nullptr),
      std::invalid_argument, "RunFold: a sensor, an estimator and a planner, or none of them");
}

TEST(Controller, PushMovesTheTableOnlyOnItsFrames) {
  Scene s;
  ControllerOptions o;
  Disturbance d = DisturbanceFor(Scenario::kPush, kShort, s.start, o.arc);
  FoldResult r = RunFold(s.model, s.start, kShort, s.goal, d, o, nullptr, nullptr, nullptr);
  ASSERT_EQ(static_cast<int>(r.table.size()), r.total_frames);
  Eigen::Vector2d prev = Eigen::Vector2d::Zero();
  for (int f = 0; f < r.total_frames; ++f) {
    const double moved = (r.table[f] - prev).norm();
    if (f >= d.push_from && f < d.push_to) {
      EXPECT_GT(moved, 0.0) << f;
    } else {
      EXPECT_EQ(moved, 0.0) << f;
    }
    prev = r.table[f];
  }
  EXPECT_NEAR(r.table.back().norm(), 0.03, 1e-9);
  EXPECT_LT(r.table.back().x(), 0);  // along d = (-0.3, 0)
  // the cloth went with the table
  FoldResult still = RunFold(s.model, s.start, kShort, s.goal, {}, o, nullptr, nullptr, nullptr);
  EXPECT_GT(MeanVertexError(r.outcome, still.outcome), 0.02);
}

}  // namespace
}  // namespace refold::correct

namespace refold::correct {
namespace {

// The check `refold correct` runs for a robot, outside RunFold.
TEST(CheckOutsideAFold, PredictionTriggersOnlyAboveTheThreshold) {
  FakePlanner planner;
  planner.goal = FlatCloth();
  planner.errors = {0.0029, 0.0031};
  const HandMotions rest(5, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  ShapeEstimate now;
  now.mesh = FlatCloth();
  now.grasped = {0, -1};
  CheckPrediction below = PredictCheck(planner, now, rest, planner.goal, 0.003, GoalFrame::kWorld);
  CheckPrediction above = PredictCheck(planner, now, rest, planner.goal, 0.003, GoalFrame::kWorld);
  EXPECT_NEAR(below.mse, 0.0029, 1e-7);
  EXPECT_FALSE(below.triggered);
  EXPECT_NEAR(above.mse, 0.0031, 1e-7);
  EXPECT_TRUE(above.triggered);
  EXPECT_LT(MeanVertexError(below.outcome, planner.goal), MeanVertexError(above.outcome, planner.goal));
}

TEST(CheckOutsideAFold, CorrectionKeepsSettleRowsAndIdleHandsZero) {
  FakePlanner planner;  // adds `shift` to hand 0's y on every row it gets
  planner.goal = FlatCloth();
  const Eigen::Vector3d step(0.001, 0, 0);
  HandMotions rest(3, {step, Eigen::Vector3d::Zero()});
  rest.resize(5, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});  // two settle rows
  ShapeEstimate now;
  now.mesh = FlatCloth();
  now.grasped = {0, -1};
  CheckCorrection c = CorrectCheck(planner, now, planner.goal, rest, 3, {true, false});
  ASSERT_EQ(c.motions.size(), 5u);
  ASSERT_EQ(planner.free_frames, std::vector<int>{3});
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(c.motions[k][0].x(), 0.001);
    EXPECT_DOUBLE_EQ(c.motions[k][0].y(), planner.shift);
  }
  for (int k = 3; k < 5; ++k) EXPECT_TRUE(c.motions[k][0].isZero()) << k;
  // a hand that holds nothing does not move, whatever the planner wrote
  CheckCorrection idle = CorrectCheck(planner, now, planner.goal, rest, 3, {false, true});
  for (const auto& row : idle.motions) EXPECT_TRUE(row[0].isZero());
  // a skipped correction hands the plan back as it was
  planner.skip = true;
  CheckCorrection skipped = CorrectCheck(planner, now, planner.goal, rest, 3, {true, false});
  EXPECT_TRUE(skipped.summary.skipped);
  for (size_t k = 0; k < rest.size(); ++k) EXPECT_EQ(skipped.motions[k][0], rest[k][0]) << k;
}

// A random tiny predictor that notices the motions, the flat cloth held by hand 0 at vertex 0,
// a goal shifted along x and a 30-frame plan that moves hand 0 for 20 frames: the NetPlanner
// tests' scene.
struct TinyNetScene {
  TinyNetScene() {
    est.mesh = start;
    est.grasped = {0, -1};
    goal.col(0).array() += 0.05f;
    for (int f = 0; f < 30; ++f) {
      for (int h = 0; h < 2; ++h) plan[f][h].setZero();
      if (f < 20) plan[f][0] = Eigen::Vector3d(0.002, 0, 0.001);
    }
  }
  // seeds torch first, so that every test's random weights are the same
  static predict::PredictorConfig SeededConfig() {
    torch::manual_seed(1);
    auto config = predict::PredictorConfig::Tiny();
    config.motion_scale = 300;
    return config;
  }
  predict::Predictor predictor{SeededConfig()};
  const Points start = FlatCloth();
  Points goal = FlatCloth();
  ShapeEstimate est;
  HandMotions plan = HandMotions(30);
};

// Successive corrections of one manipulation share the total trust region: their release
// shifts add up to at most max_total_release_shift, and Begin starts a fresh budget.
TEST(NetPlanner, CorrectionsShareTheManipulationsTrustRegion) {
  TinyNetScene s;
  OptimizerOptions o;
  o.method = Method::kCem;
  o.max_release_shift = 0.05;        // normalized units, per correction
  o.max_total_release_shift = 0.08;  // over the manipulation
  o.loss_threshold = 1e-30;
  NetPlanner planner(&s.predictor, o);
  auto release_shift = [&](const HandMotions& m) {  // normalized units, hand 0
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (int f = 0; f < 30; ++f) d += m[f][0] - s.plan[f][0];
    return d.norm() * kNormScale;
  };
  for (int round = 0; round < 2; ++round) {
    planner.Begin(s.start, s.goal);
    HandMotions m = s.plan;
    std::vector<double> shifts;
    for (int k = 0; k < 4; ++k) {
      planner.Correct(s.est, s.goal, 20, &m);
      shifts.push_back(release_shift(m));
    }
    EXPECT_LE(shifts[0], 0.05 + 1e-6) << round;
    EXPECT_GT(shifts[0], 0.02) << round;             // the first correction moves
    EXPECT_GT(shifts[1], shifts[0] + 1e-3) << round;  // the second moves on
    EXPECT_LE(shifts.back(), 0.08 + 1e-6) << round;  // all four stay in the total
  }
}

TEST(NetPlanner, ADeclinedCorrectionGivesItsShareOfTheTrustRegionBack) {
  TinyNetScene s;
  OptimizerOptions o;
  o.method = Method::kCem;
  o.max_release_shift = 0.05;
  o.max_total_release_shift = 0.05;  // one correction may use all of it
  o.loss_threshold = 1e-30;
  NetPlanner planner(&s.predictor, o);
  planner.Begin(s.start, s.goal);
  HandMotions first = s.plan;
  planner.Correct(s.est, s.goal, 20, &first);
  ASSERT_NE(first, s.plan);
  planner.Declined();  // the plan stays `plan`, and so does what the trust region has left
  HandMotions again = s.plan;
  planner.Correct(s.est, s.goal, 20, &again);
  EXPECT_EQ(again, first);  // the same search from the same state
  HandMotions third = s.plan;  // not declined: the search from `plan` now has less room
  planner.Correct(s.est, s.goal, 20, &third);
  EXPECT_NE(third, first);
}

}  // namespace
}  // namespace refold::correct
