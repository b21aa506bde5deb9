#include "core/metrics.h"

#include <gtest/gtest.h>

#include "core/symmetry.h"

namespace refold {

TEST(Metrics, MeanVertexErrorInClothSideUnits) {
  Points a = FlatCloth(), b = FlatCloth();
  b.col(2).array() += 0.012f;  // 1.2 cm everywhere = 0.05 side
  EXPECT_NEAR(MeanVertexError(a, b), 0.05, 1e-6);
}

TEST(Metrics, MinOverLabelingsFindsTheRelabeling) {
  Points truth = FlatCloth();
  truth.col(2) = truth.col(0).array().square();  // break the symmetry of the flat cloth's z
  truth(5, 2) += 0.01f;
  Points est = ApplySymmetry(truth, 6);
  int best = -1;
  EXPECT_NEAR(MinSymmetryVertexError(truth, est, &best), 0.0, 1e-7);
  EXPECT_EQ(best, 6);
  EXPECT_GT(MeanVertexError(truth, est), 0.1);
}

TEST(Metrics, NormalizedMseScalesMeters) {
  Points a = FlatCloth(), b = FlatCloth();
  b.col(0).array() += 0.24f / 1.4f;  // 1 normalized unit in x for every vertex
  EXPECT_NEAR(NormalizedMse(a, b), 1.0 / 3.0, 1e-5);
}

TEST(Metrics, IouOfShapeWithItselfIsOne) {
  Points a = FlatCloth();
  EXPECT_DOUBLE_EQ(XyIou(a, a), 1.0);
}

TEST(Metrics, IouOfDisjointShapesIsZero) {
  Points a = FlatCloth(), b = FlatCloth();
  b.col(0).array() += 0.5f;
  EXPECT_DOUBLE_EQ(XyIou(a, b), 0.0);
}

TEST(Metrics, IouWithItsHalfFoldIsOneHalf) {
  // fold the x > 0 half onto the x < 0 half: the projection is half the cloth
  Points a = FlatCloth(), half = FlatCloth();
  for (int r = 0; r < kVertices; ++r) {
    if (half(r, 0) > 0) {
      half(r, 0) = -half(r, 0);
      half(r, 2) = 0.002f;
    }
  }
  // vertex columns 16..31 (x > 0) fold onto 15..0: the folded shape spans x in
  // [-0.12, -0.12/31], so the exact IoU is (1 - 1/31) / 2; rasterization adds ~1 pixel of error.
  EXPECT_NEAR(XyIou(a, half), (1.0 - 1.0 / 31) / 2, 0.002);
}

}  // namespace refold
