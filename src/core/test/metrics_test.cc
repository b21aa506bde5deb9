#include "core/metrics.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include "core/error.h"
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

TEST(Metrics, ClothGoalFrameIgnoresWhereOnTheTableTheShapeLies) {
  Points goal = FlatCloth();
  goal.col(2) = goal.col(0).array().square();  // some relief, so z is seen to stay
  Points moved = goal;
  moved.col(0).array() += 0.03f;  // 3 cm along x, 1 cm along y
  moved.col(1).array() -= 0.01f;
  EXPECT_GT(MeanVertexError(InGoalFrame(moved, goal, GoalFrame::kWorld), goal), 0.1);
  EXPECT_NEAR(MeanVertexError(InGoalFrame(moved, goal, GoalFrame::kCloth), goal), 0.0, 1e-6);
  // a lift is not a shift on the table: the cloth frame keeps z
  Points lifted = goal;
  lifted.col(2).array() += 0.012f;
  EXPECT_NEAR(MeanVertexError(InGoalFrame(lifted, goal, GoalFrame::kCloth), goal), 0.05, 1e-6);
  // the bounding-box centres meet, not the means: one outlying vertex moves the box
  Points stretched = goal;
  stretched(0, 0) -= 0.024f;  // corner (0, 0) 2.4 cm further out in -x
  const Points framed = InGoalFrame(stretched, goal, GoalFrame::kCloth);
  EXPECT_NEAR(framed(1, 0) - goal(1, 0), 0.012, 1e-6);
}

TEST(Metrics, ParseGoalFrameNamesTheChoices) {
  EXPECT_EQ(ParseGoalFrame("world"), GoalFrame::kWorld);
  EXPECT_EQ(ParseGoalFrame(ToString(GoalFrame::kCloth)), GoalFrame::kCloth);
  try {
    ParseGoalFrame("table");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "unknown goal frame 'table' (known: world, cloth)");
  }
}

// The flat cloth covers its side squared (to the raster's cell), wherever it lies; folded onto
// its right half (32 columns: the two middle ones meet at x = h/2) it covers side (side/2 - h/2).
TEST(Metrics, XyAreaOfTheFlatClothIsItsSideSquared) {
  const double side2 = kClothSide * kClothSide;
  Points flat = FlatCloth();
  EXPECT_NEAR(XyArea(flat, 0.0005), side2, 0.01 * side2);
  flat.col(0).array() += 3.0f;
  EXPECT_NEAR(XyArea(flat, 0.0005), side2, 0.01 * side2);
  Points folded = FlatCloth();
  for (int v = 0; v < kVertices; ++v) folded(v, 0) = std::abs(folded(v, 0));
  const double h = kClothSide / (kGrid - 1);
  EXPECT_NEAR(XyArea(folded, 0.0005), kClothSide * (kClothSide / 2 - h / 2), 0.01 * side2);
  EXPECT_THROWS_MESSAGE(XyArea(flat, 0.0), std::invalid_argument, "XyArea: pixel must be > 0");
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
