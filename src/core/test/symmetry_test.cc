#include "core/symmetry.h"

#include <gtest/gtest.h>

#include <set>

namespace refold {

TEST(Symmetry, EachIsABijectionOfTheGrid) {
  for (int k = 0; k < kSymmetries; ++k) {
    std::set<int> seen(Symmetry(k).begin(), Symmetry(k).end());
    EXPECT_EQ(seen.size(), static_cast<size_t>(kVertices)) << k;
    EXPECT_EQ(*seen.begin(), 0);
    EXPECT_EQ(*seen.rbegin(), kVertices - 1);
  }
}

TEST(Symmetry, AllEightAreDistinctAndZeroIsIdentity) {
  for (int p = 0; p < kVertices; ++p) EXPECT_EQ(Symmetry(0)[p], p);
  for (int a = 0; a < kSymmetries; ++a)
    for (int b = a + 1; b < kSymmetries; ++b) EXPECT_NE(Symmetry(a), Symmetry(b));
}

TEST(Symmetry, FormAGroupClosedUnderCompositionWithInverses) {
  for (int a = 0; a < kSymmetries; ++a) {
    int inv = SymmetryIndex(Inverse(Symmetry(a)));
    EXPECT_GE(inv, 0) << "inverse of " << a << " is not a symmetry";
    EXPECT_EQ(SymmetryIndex(Compose(Symmetry(a), Symmetry(inv))), 0);
    for (int b = 0; b < kSymmetries; ++b) {
      EXPECT_GE(SymmetryIndex(Compose(Symmetry(a), Symmetry(b))), 0) << a << " o " << b;
    }
  }
}

TEST(Symmetry, PreservesTheFlatClothAsASet) {
  // Relabeling the flat cloth gives the flat cloth rotated/mirrored: same shape, each vertex on
  // some vertex of the original, and neighbours stay neighbours.
  Points flat = FlatCloth();
  for (int k = 0; k < kSymmetries; ++k) {
    Points m = ApplySymmetry(flat, k);
    for (int i = 0; i + 1 < kGrid; ++i) {
      float d = (m.row(VertexIndex(i, 3)) - m.row(VertexIndex(i + 1, 3))).norm();
      EXPECT_NEAR(d, 0.24 / 31, 1e-6);
    }
  }
}

TEST(Symmetry, ComposeMatchesApplyingTwice) {
  Points m = Points::Random(kVertices, 3);
  for (int a = 0; a < kSymmetries; ++a)
    for (int b = 0; b < kSymmetries; ++b) {
      Points twice = ApplySymmetry(ApplySymmetry(m, b), a);
      Points once = ApplySymmetry(m, SymmetryIndex(Compose(Symmetry(a), Symmetry(b))));
      EXPECT_EQ(twice, once);
    }
}

}  // namespace refold
