#include "estimate/gaussian_mesh.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <cmath>

#include "core/error.h"
#include "core/symmetry.h"
#include "estimate/test/test_shapes.h"

namespace refold::estimate {
namespace {

GaussianMesh Constant(float mu, float sigma) {
  return {Points::Constant(kVertices, 3, mu), Points::Constant(kVertices, 3, sigma)};
}

TEST(GaussianNll, HandComputedCases) {
  // unit variances: only the squared error counts, 1/2 * 2^2 = 2
  Points x = Points::Zero(kVertices, 3);
  x(7, 1) = 2.0f;
  EXPECT_NEAR(GaussianNll(x, Constant(0.0f, 1.0f)), 2.0, 1e-9);
  // x = mu, sigma = e: every coordinate gives 1/2 ln e = 1/2
  EXPECT_NEAR(GaussianNll(Points::Zero(kVertices, 3), Constant(0.0f, std::exp(1.0f))),
              0.5 * 3 * kVertices, 1e-3);
  // one coordinate off by 0.1 at the floor variance 0.05: 1/2 * 0.01 / 0.05 = 0.1, plus the
  // ln-sigma terms 3072 * 1/2 ln 0.05
  x.setZero();
  x(0, 2) = 0.1f;
  EXPECT_NEAR(GaussianNll(x, Constant(0.0f, 0.05f)), 0.1 + 0.5 * 3 * kVertices * std::log(0.05),
              1e-3);
}

TEST(GaussianNll, MinOverLabelingsFindsTheRelabeledTruth) {
  Points truth = testing::Scaled(testing::LiftedCorner());
  for (int k = 0; k < kSymmetries; ++k) {
    GaussianMesh e{ApplySymmetry(truth, k), Points::Constant(kVertices, 3, 1.0f)};
    int best = -1;
    EXPECT_NEAR(MinSymmetryNll(truth, e, &best), 0.0, 1e-9) << "k=" << k;
    EXPECT_EQ(best, k);
    if (k != 0) {
      EXPECT_GT(GaussianNll(truth, e), 1.0);
    }
  }
}

TEST(GaussianNll, MinOverLabelingsOfTwoCandidatesByHand) {
  // mu is the identity labeling except one vertex: labeling 0 misses by 1 in x (NLL 1/2), every
  // other labeling of the flat grid misses most vertices.
  Points truth = FlatCloth();
  GaussianMesh e{truth, Points::Constant(kVertices, 3, 1.0f)};
  e.mu(3, 0) += 1.0f;
  int best = -1;
  EXPECT_NEAR(MinSymmetryNll(truth, e, &best), 0.5, 1e-6);
  EXPECT_EQ(best, 0);
}

TEST(GaussianMesh, CheckRejectsBadEstimates) {
  GaussianMesh e = Constant(0.0f, 1.0f);
  EXPECT_NO_THROW(e.Check("e"));
  e.sigma(3, 1) = 0.0f;
  EXPECT_THROWS_MESSAGE(e.Check("e"), InputError, "sigma: variances must be > 0");
  e = Constant(0.0f, 1.0f);
  e.mu(2, 2) = NAN;
  EXPECT_THROWS_MESSAGE(e.Check("e"), InputError, "mu: point 2 is not finite");
  e.mu.resize(10, 3);
  EXPECT_THROWS_MESSAGE(e.Check("e"), InputError,
                        "mu: expected a 32x32 grid mesh (1024 vertices), got 10 vertices");
}

}  // namespace
}  // namespace refold::estimate
