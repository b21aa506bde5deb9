#include "estimate/refine.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/normalize.h"
#include "core/rng.h"
#include "core/test/expect_throws_message.h"
#include "estimate/test/test_shapes.h"

namespace refold::estimate {
namespace {

using testing::BentCloth;
using testing::LiftedCorner;
using testing::NoisyEstimate;

// a point away from every kink: mu_z != s_z and no zero-length spring
Eigen::MatrixXd Jitter(const Points& base, double amount, uint64_t seed) {
  Rng rng(seed);
  Eigen::MatrixXd m = base.cast<double>();
  for (int v = 0; v < kVertices; ++v)
    for (int c = 0; c < 3; ++c) m(v, c) += rng.Uniform(-amount, amount);
  return m;
}

TEST(Refiner, ReferenceGradientMatchesFiniteDifferences) {
  Points truth = testing::Scaled(BentCloth());
  GaussianMesh e = NoisyEstimate(truth, 0.02, 0.05, 0.3, 1);
  Refiner refiner;
  Eigen::MatrixXd s = Jitter(truth, 0.01, 2);
  Eigen::MatrixXd g;
  refiner.ReferenceLoss(e, s, &g);
  Rng pick(3);
  const double h = 1e-6;
  for (int trial = 0; trial < 200; ++trial) {
    const int v = static_cast<int>(pick.Below(kVertices)), c = static_cast<int>(pick.Below(3));
    if (c == 2 && std::abs(s(v, 2) - e.mu(v, 2)) < 2 * h) continue;  // the up-bias kink
    Eigen::MatrixXd sp = s, sm = s;
    sp(v, c) += h;
    sm(v, c) -= h;
    const double fd =
        (refiner.ReferenceLoss(e, sp).total - refiner.ReferenceLoss(e, sm).total) / (2 * h);
    EXPECT_NEAR(g(v, c), fd, 1e-4 * std::max(1.0, std::abs(fd))) << "v=" << v << " c=" << c;
  }
}

TEST(Refiner, FastKernelMatchesReference) {
  Points truth = testing::Scaled(LiftedCorner());
  GaussianMesh e = NoisyEstimate(truth, 0.03, 0.05, 0.5, 4);
  Refiner refiner;
  Eigen::MatrixXd s = Jitter(truth, 0.02, 5);
  Eigen::MatrixXd g_ref;
  RefineLoss ref = refiner.ReferenceLoss(e, s, &g_ref);
  Points g_fast;
  RefineLoss fast = refiner.Loss(e, s.cast<float>(), &g_fast);
  EXPECT_NEAR(fast.nll, ref.nll, 1e-4 * ref.nll);
  EXPECT_NEAR(fast.spring, ref.spring, 1e-4 * ref.spring);
  EXPECT_NEAR(fast.up, ref.up, 1e-4 * ref.up + 1e-9);
  EXPECT_NEAR(fast.total, ref.total, 1e-4 * ref.total);
  // normalized error bound over the whole gradient
  const double err = (g_fast.cast<double>() - g_ref).norm() / g_ref.norm();
  EXPECT_LT(err, 1e-4);
}

TEST(Refiner, SpringCountsAndRestLengthsInNormalizedUnits) {
  // the flat cloth is at rest: zero spring energy; scaling it by 1.1 stretches every spring by 10%
  Refiner refiner;
  Points flat = testing::Scaled(FlatCloth());
  GaussianMesh e{flat, Points::Constant(kVertices, 3, 1.0f)};
  EXPECT_NEAR(refiner.ReferenceLoss(e, flat.cast<double>()).spring, 0.0, 1e-10);
  const double h = 1.4 / 31;
  const double want = 0.01 * (1984 * h * h + 1922 * 2 * h * h + 1920 * 4 * h * h);
  EXPECT_NEAR(refiner.ReferenceLoss(e, 1.1 * flat.cast<double>()).spring, want, 1e-6 * want);
}

TEST(Refiner, LowersItsLossAndKeepsVerticesAboveTheTable) {
  Points truth = testing::Scaled(LiftedCorner());
  GaussianMesh e = NoisyEstimate(truth, 0.03, 0.05, 0.5, 7);
  for (int v = 0; v < kVertices; v += 5) e.mu(v, 2) = -0.05f;  // some mu below the table
  Refiner refiner;
  Points mesh = e.mu;
  RefineSummary s = refiner.Refine(e, &mesh);
  EXPECT_LT(s.final_loss, 0.5 * s.initial_loss) << s.message;
  EXPECT_GT(s.iterations, 5);
  EXPECT_LE(s.iterations, 300);
  EXPECT_GE(mesh.col(2).minCoeff(), 0.0f);
  EXPECT_NEAR(refiner.Loss(e, mesh).total, s.final_loss, 1e-4 * s.final_loss);
  // refinement denoises: closer to the truth than mu
  const double mu_err = (e.mu - truth).rowwise().norm().mean();
  const double r_err = (mesh - truth).rowwise().norm().mean();
  EXPECT_LT(r_err, mu_err);
}

TEST(Refiner, PerfectConfidentEstimateStaysWithinOneMillimetre) {
  for (const Points& world : {FlatCloth(), BentCloth(), BentCloth(0.0, 0.08), testing::FoldedCloth()}) {
    Points truth = testing::Scaled(world);
    GaussianMesh e{truth, Points::Constant(kVertices, 3, static_cast<float>(kSigmaFloor))};
    Refiner refiner;
    Points mesh = e.mu;
    RefineSummary s = refiner.Refine(e, &mesh);
    const double max_mm = (mesh - truth).rowwise().norm().maxCoeff() / kNormScale * 1000.0;
    EXPECT_LT(max_mm, 1.0) << s.message;
  }
}

TEST(Refiner, StabilizationRuleStopsBeforeTheLimit) {
  Points truth = testing::Scaled(BentCloth());
  GaussianMesh e = NoisyEstimate(truth, 0.01, 0.05, 0.2, 9);
  Refiner refiner;
  Points mesh = e.mu;
  RefineSummary s = refiner.Refine(e, &mesh);
  EXPECT_TRUE(s.converged) << s.message;
  EXPECT_LT(s.iterations, 300);
  // with the rule off, the limit is reached
  RefineOptions o;
  o.window = 50;
  o.max_iterations = 40;
  Refiner strict(o);
  mesh = e.mu;
  RefineSummary s2 = strict.Refine(e, &mesh);
  EXPECT_EQ(s2.iterations, 40);
  EXPECT_FALSE(s2.converged);
}

TEST(RefineOptions, ValidateNamesTheField) {
  RefineOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.step = 0.0;
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("step"), std::string::npos);
  }
  o = RefineOptions{};
  o.window = 0;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument, "RefineOptions.window must be >= 1");
  o = RefineOptions{};
  o.max_iterations = -1;
  EXPECT_THROWS_MESSAGE(Refiner{o}, std::invalid_argument,
                        "RefineOptions.max_iterations must be >= 0");
}

TEST(Refiner, RejectsMalformedInput) {
  Refiner refiner;
  GaussianMesh e{Points::Zero(kVertices, 3), Points::Constant(kVertices, 3, 0.05f)};
  Points mesh = Points::Zero(10, 3);
  EXPECT_THROWS_MESSAGE(refiner.Refine(e, &mesh), InputError,
                        "refinement initial mesh: expected a 32x32 grid mesh");
  mesh = Points::Zero(kVertices, 3);
  mesh(5, 0) = NAN;
  EXPECT_THROWS_MESSAGE(refiner.Refine(e, &mesh), InputError,
                        "refinement initial mesh: point 5 is not finite");
  mesh(5, 0) = 0.0f;
  e.sigma(1, 1) = -1.0f;
  EXPECT_THROWS_MESSAGE(refiner.Refine(e, &mesh), InputError,
                        "refinement estimate sigma: variances must be > 0");
}

}  // namespace
}  // namespace refold::estimate
