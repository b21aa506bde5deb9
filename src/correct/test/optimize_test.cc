#include "correct/optimize.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/test/expect_throws_message.h"
#include "predict/config.h"

namespace refold::correct {
namespace {

using torch::indexing::Slice;

constexpr int kFree = 24, kSettle = 10;

// A tiny net with random weights whose outcome depends clearly on the motions: at the default
// motion scale (50) a random tiny LSTM barely notices per-frame motions of 0.01 units.
predict::Predictor TinyPredictor() {
  torch::manual_seed(3);
  auto c = predict::PredictorConfig::Tiny();
  c.motion_scale = 300;
  predict::Predictor p(c);
  p.To(torch::kFloat64);  // its outcome differences are ~1e-6: below float32 resolution
  return p;
}

torch::Tensor Shape() {
  Points flat = FlatCloth();
  flat *= static_cast<float>(kNormScale);
  return predict::ShapeInput(flat, {VertexIndex(31, 31), -1});
}

torch::Tensor Motions(double dx, double dy) {
  auto m = torch::zeros({1, kFree + kSettle, 6});
  m.index({0, Slice(0, kFree), 0}).fill_(dx);
  m.index({0, Slice(0, kFree), 1}).fill_(dy);
  m.index({0, Slice(0, kFree), 2}).fill_(0.002);
  return m;
}

TrajectoryProblem Problem(const predict::Predictor& p, const torch::Tensor& goal_motions) {
  TrajectoryProblem pr;
  pr.shape = Shape();
  pr.goal = p.Final(pr.shape, goal_motions)[0];
  pr.motions = Motions(-0.01, 0.0);
  pr.free_frames = kFree;
  pr.hand_active = {true, false};
  return pr;
}

TEST(TrajectoryLoss, IsMsePlusWeightedMeanHandPathLength) {
  auto goal = torch::zeros({kVertices, 3});
  auto out = torch::full({1, kVertices, 3}, 0.1);
  auto m = torch::zeros({1, 4, 6});
  m.index({0, Slice(), 0}).fill_(0.3);
  m.index({0, Slice(), 1}).fill_(0.4);  // |motion| = 0.5 per frame, 4 frames, one hand
  auto l = TrajectoryLoss(out, m, goal, 0.01, 1);
  EXPECT_NEAR(l[0].item<double>(), 0.01 + 0.01 * 2.0, 1e-6);
  auto l2 = TrajectoryLoss(out, m, goal, 0.01, 2);
  EXPECT_NEAR(l2[0].item<double>(), 0.01 + 0.01 * 1.0, 1e-6);
}

TEST(TrajectoryLoss, ClothFrameMatchesTheMeshMetricAndItsGradientTheDifferences) {
  torch::manual_seed(3);
  auto goal = torch::rand({kVertices, 3}, torch::kFloat64);
  auto out = torch::rand({2, kVertices, 3}, torch::kFloat64);
  auto m = torch::zeros({2, 4, 6}, torch::kFloat64);
  // the batched tensor form agrees with the mesh form of core/metrics.h
  Points g(kVertices, 3), o(kVertices, 3);
  for (int i = 0; i < kVertices; ++i) {
    for (int k = 0; k < 3; ++k) {
      g(i, k) = static_cast<float>(goal[i][k].item<double>());
      o(i, k) = static_cast<float>(out[1][i][k].item<double>());
    }
  }
  const Points framed = InGoalFrame(o, g, GoalFrame::kCloth);
  auto framed_t = OutcomeInGoalFrame(out, goal, GoalFrame::kCloth);
  for (int i : {0, 100, 1023}) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(framed_t[1][i][k].item<double>(), framed(i, k), 1e-5);
  }
  // translation in XY costs nothing in the cloth frame, everything in the world frame
  auto shifted = out.clone();
  shifted.index({Slice(), Slice(), 0}) += 0.3;
  EXPECT_NEAR((TrajectoryLoss(shifted, m, goal, 0, 1, GoalFrame::kCloth) -
               TrajectoryLoss(out, m, goal, 0, 1, GoalFrame::kCloth)).abs().max().item<double>(),
              0.0, 1e-12);
  EXPECT_GT((TrajectoryLoss(shifted, m, goal, 0, 1) - TrajectoryLoss(out, m, goal, 0, 1))
                .abs().max().item<double>(), 0.01);
  // the gradient through the bounding-box centre against central differences
  auto x = out.clone().requires_grad_(true);
  TrajectoryLoss(x, m, goal, 0, 1, GoalFrame::kCloth).sum().backward();
  const double h = 1e-6;
  const int64_t extreme = out[0].select(1, 0).argmax().item<int64_t>();  // sets the box's x
  for (int64_t i : {int64_t{0}, int64_t{37}, extreme}) {
    for (int k = 0; k < 3; ++k) {
      auto plus = out.clone(), minus = out.clone();
      plus[0][i][k] += h;
      minus[0][i][k] -= h;
      const double fd = (TrajectoryLoss(plus, m, goal, 0, 1, GoalFrame::kCloth)[0] -
                         TrajectoryLoss(minus, m, goal, 0, 1, GoalFrame::kCloth)[0])
                            .item<double>() / (2 * h);
      EXPECT_NEAR(x.grad()[0][i][k].item<double>(), fd, 1e-7) << i << " " << k;
    }
  }
}

TEST(OptimizeTrajectory, AdamLowersTheLossOnAReachableGoal) {
  auto p = TinyPredictor();
  TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.004));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;  // run to the cap
  o.length_weight = 0;
  o.adam.max_iterations = 30;
  o.adam.learning_rate = 1e-3;
  CorrectionSummary s = OptimizeTrajectory(p, &pr, o);
  EXPECT_GT(s.initial_loss, 0.0);
  EXPECT_LT(s.final_loss, 0.5 * s.initial_loss) << s.message;
  EXPECT_EQ(s.iterations, 30);
  EXPECT_FALSE(s.converged);
  EXPECT_EQ(s.method, "adam");
}

TEST(OptimizeTrajectory, SettleFramesAndIdleHandsStayZero) {
  auto p = TinyPredictor();
  for (Method method : {Method::kAdam, Method::kCem}) {
    TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.004));
    OptimizerOptions o;
    o.method = method;
    o.loss_threshold = 1e-30;
    o.adam.max_iterations = 5;
    o.cem.iterations = 2;
    OptimizeTrajectory(p, &pr, o);
    auto settle = pr.motions.index({0, Slice(kFree, torch::indexing::None)});
    EXPECT_EQ(settle.abs().max().item<double>(), 0.0) << ToString(method);
    auto idle = pr.motions.index({0, Slice(), Slice(3, 6)});
    EXPECT_EQ(idle.abs().max().item<double>(), 0.0) << ToString(method);
    auto moved = pr.motions.index({0, Slice(0, kFree), Slice(0, 3)}) -
                 Motions(-0.01, 0.0).index({0, Slice(0, kFree), Slice(0, 3)});
    EXPECT_GT(moved.abs().max().item<double>(), 0.0) << ToString(method);
  }
}

TEST(OptimizeTrajectory, CemLowersTheLossOnAReachableGoal) {
  auto p = TinyPredictor();
  TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.004));
  OptimizerOptions o;
  o.method = Method::kCem;
  o.loss_threshold = 1e-30;
  o.length_weight = 0;
  CorrectionSummary s = OptimizeTrajectory(p, &pr, o);
  EXPECT_LT(s.final_loss, 0.5 * s.initial_loss) << s.message;
  EXPECT_EQ(s.rollouts, 1 + o.cem.iterations * o.cem.population);
  // the returned trajectory scores what the summary says
  auto out = p.Final(pr.shape, pr.motions);
  EXPECT_NEAR(TrajectoryLoss(out, pr.motions, pr.goal, 0, 1)[0].item<double>(), s.final_loss,
              1e-6);
}

// cem_sigma_mid = 0: the correction is a release-point shift spread evenly over the free
// frames, so every free frame changes by the same vector.
TEST(OptimizeTrajectory, CemWithoutMidCourseOffsetsOnlyShiftsTheReleasePoint) {
  auto p = TinyPredictor();
  TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.004));
  const auto before = pr.motions.clone();
  OptimizerOptions o;
  o.method = Method::kCem;
  o.cem.sigma_mid = 0;
  o.loss_threshold = 1e-30;
  CorrectionSummary s = OptimizeTrajectory(p, &pr, o);
  EXPECT_LT(s.final_loss, s.initial_loss);
  auto change = (pr.motions - before).index({0, Slice(0, kFree), Slice(0, 3)});  // [kFree, 3]
  EXPECT_GT(change.abs().max().item<double>(), 1e-6);
  EXPECT_LT((change - change[0].unsqueeze(0)).abs().max().item<double>(), 1e-6);
}

TEST(OptimizeTrajectory, LeavesATrajectoryThatReachesTheGoalAlone) {
  auto p = TinyPredictor();
  for (Method method : {Method::kAdam, Method::kCem}) {
    TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.0));  // goal = its own outcome
    auto before = pr.motions.clone();
    OptimizerOptions o;
    o.method = method;
    CorrectionSummary s = OptimizeTrajectory(p, &pr, o);
    EXPECT_EQ(s.iterations, 0) << ToString(method);
    EXPECT_TRUE(s.converged);
    EXPECT_LT(s.initial_mse, 1e-10);
    EXPECT_TRUE(torch::equal(before, pr.motions)) << ToString(method);
  }
}

TEST(OptimizeTrajectory, TrustRegionBoundsTheReleaseShift) {
  auto p = TinyPredictor();
  // the goal needs a release shift of 24 * 0.004 = 0.096
  auto shift_of = [&](Method method, double bound, CorrectionSummary* s) {
    TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.004));
    const auto before = pr.motions.clone();
    OptimizerOptions o;
    o.method = method;
    o.goal_frame = GoalFrame::kWorld;  // the tiny net's outcome mostly moves with the release
    o.max_release_shift = bound;
    o.loss_threshold = 1e-30;  // run to the cap
    o.length_weight = 0;
    o.adam.learning_rate = 5e-3;
    o.adam.max_iterations = 60;
    o.cem.iterations = 20;
    o.cem.sigma_end = 0.1;
    *s = OptimizeTrajectory(p, &pr, o);
    auto d = (pr.motions - before).index({0, Slice(0, kFree), Slice(0, 3)}).sum(0);
    return d.norm().item<double>();
  };
  for (Method method : {Method::kAdam, Method::kCem}) {
    CorrectionSummary free_run, bounded;
    EXPECT_GT(shift_of(method, 0, &free_run), 0.006) << ToString(method);  // unbounded: far
    const double shift = shift_of(method, 0.004, &bounded);
    EXPECT_LE(shift, 0.004 + 1e-9) << ToString(method);
    EXPECT_GT(shift, 0.003) << ToString(method);  // it still moves towards the goal
    EXPECT_LT(bounded.final_loss, bounded.initial_loss) << ToString(method);
  }
  OptimizerOptions bad;
  bad.max_release_shift = -1;
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "OptimizerOptions.max_release_shift must be finite and >= 0");
  OptimizerOptions no_threads;
  no_threads.gauss_newton.rollout_threads = 0;
  EXPECT_THROWS_MESSAGE(no_threads.Validate(), std::invalid_argument,
                        "GaussNewtonOptions.rollout_threads must be in [1, 64]");
}

// The whole-manipulation bound counts what earlier corrections moved: with 0.003 already used
// along x and a total of 0.004, this correction may only bring the sum to the 0.004 ball.
TEST(OptimizeTrajectory, TotalTrustRegionCountsEarlierCorrections) {
  auto p = TinyPredictor();
  for (Method method : {Method::kAdam, Method::kCem}) {
    for (double prior_x : {0.0, 0.003}) {
      TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.004));  // needs a shift of 0.096
      pr.prior_release_shift[0] = {prior_x, 0, 0};
      const auto before = pr.motions.clone();
      OptimizerOptions o;
      o.method = method;
      o.goal_frame = GoalFrame::kWorld;  // as above
      o.max_release_shift = 0;  // no per-correction bound: only the total one acts
      o.max_total_release_shift = 0.004;
      o.loss_threshold = 1e-30;
      o.length_weight = 0;
      o.adam.learning_rate = 5e-3;
      o.adam.max_iterations = 60;
      o.cem.iterations = 20;
      CorrectionSummary s = OptimizeTrajectory(p, &pr, o);
      auto d = (pr.motions - before).index({0, Slice(0, kFree), Slice(0, 3)}).sum(0);
      d[0] += prior_x;
      EXPECT_LE(d.norm().item<double>(), 0.004 + 1e-9) << ToString(method) << " " << prior_x;
      EXPECT_GT(d.norm().item<double>(), 0.003) << ToString(method) << " " << prior_x;
      EXPECT_LT(s.final_loss, s.initial_loss) << ToString(method);
    }
  }
  OptimizerOptions bad;
  bad.max_total_release_shift = NAN;
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "OptimizerOptions.max_total_release_shift must be finite and >= 0");
}

TEST(OptimizeTrajectory, RejectsMalformedProblems) {
  auto p = TinyPredictor();
  TrajectoryProblem pr = Problem(p, Motions(-0.01, 0.0));
  pr.goal = torch::zeros({32, 32});
  EXPECT_THROWS_MESSAGE(OptimizeTrajectory(p, &pr), InputError,
                        "goal: expected [1024, 3], got [32, 32]");
  pr = Problem(p, Motions(-0.01, 0.0));
  pr.goal[5][1] = NAN;
  EXPECT_THROWS_MESSAGE(OptimizeTrajectory(p, &pr), InputError, "goal: not finite (NaN)");
  pr = Problem(p, Motions(-0.01, 0.0));
  pr.free_frames = 1000;
  EXPECT_THROWS_MESSAGE(OptimizeTrajectory(p, &pr), InputError,
                        "trajectory problem: free_frames 1000 outside [0, 34]");
  OptimizerOptions bad;
  bad.adam.learning_rate = -1;
  pr = Problem(p, Motions(-0.01, 0.0));
  EXPECT_THROWS_MESSAGE(OptimizeTrajectory(p, &pr, bad), std::invalid_argument,
                        "AdamOptions.learning_rate must be finite and > 0");
}

}  // namespace
}  // namespace refold::correct
