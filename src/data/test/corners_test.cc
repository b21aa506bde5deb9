#include "data/corners.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

namespace refold::data {

TEST(ConvexCorners, FlatClothGivesItsFourCornerVertices) {
  std::vector<Corner> c = ConvexCorners(FlatCloth());
  std::set<int> v;
  for (const Corner& k : c) v.insert(k.vertex);
  EXPECT_EQ(v, (std::set<int>{VertexIndex(0, 0), VertexIndex(0, 31), VertexIndex(31, 0),
                              VertexIndex(31, 31)}));
  for (const Corner& k : c) EXPECT_NEAR(k.fill, 0.25, 0.08);
}

TEST(ConvexCorners, RotatedClothStillGivesItsCorners) {
  Points mesh = FlatCloth();
  double a = 0.4;
  for (int r = 0; r < kVertices; ++r) {
    float x = mesh(r, 0), y = mesh(r, 1);
    mesh(r, 0) = static_cast<float>(std::cos(a) * x - std::sin(a) * y + 0.05);
    mesh(r, 1) = static_cast<float>(std::sin(a) * x + std::cos(a) * y);
  }
  std::set<int> v;
  for (const Corner& k : ConvexCorners(mesh)) v.insert(k.vertex);
  EXPECT_EQ(v, (std::set<int>{0, 31, 992, 1023}));
}

TEST(ConvexCorners, FoldedClothGivesTheTopLayerAndNoConcaveCorner) {
  // fold the half with i >= 16 over the half i < 16 along the line x = 0.0 (diagonal-free
  // fold of a rectangle): the silhouette is a rectangle half as wide; its corners on the fold
  // edge carry the vertices of the fold, the outer corners the top layer's corners.
  Points mesh = FlatCloth();
  for (int i = 16; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      int v = VertexIndex(i, j);
      mesh(v, 0) = -mesh(v, 0);
      mesh(v, 2) = 0.004f;
    }
  }
  std::vector<Corner> c = ConvexCorners(mesh);
  ASSERT_GE(c.size(), 2u);
  for (const Corner& k : c) {
    EXPECT_LT(k.fill, 0.40);
    // the outer corners (x = -0.12) must be grasped on the top layer (i = 31)
    if (k.xy.x() < -0.1) EXPECT_EQ(VertexRow(k.vertex), 31) << k.vertex;
  }
}

TEST(ConvexCorners, LShapeHasNoCornerAtItsConcaveVertex) {
  // drop the quadrant i >= 16, j >= 16 far below nothing: fold it under the cloth so the
  // silhouette is an L (3 quadrants)
  Points mesh = FlatCloth();
  for (int i = 16; i < kGrid; ++i) {
    for (int j = 16; j < kGrid; ++j) {
      int v = VertexIndex(i, j);
      mesh(v, 0) = -mesh(v, 0);  // onto quadrant i < 16, j >= 16
      mesh(v, 2) = 0.004f;
    }
  }
  Silhouette s = RasterizeSilhouette(mesh, 0.002);
  for (const Corner& k : ConvexCorners(mesh)) {
    EXPECT_LT(s.FillFraction(k.xy, 0.01), 0.40);
    EXPECT_GT((k.xy - Eigen::Vector2d(0.0, 0.0)).norm(), 0.01);  // not the concave corner
  }
}

TEST(Silhouette, FillFractionOfEdgeAndInterior) {
  Silhouette s = RasterizeSilhouette(FlatCloth(), 0.002);
  EXPECT_NEAR(s.FillFraction({0.0, 0.0}, 0.01), 1.0, 1e-9);
  EXPECT_NEAR(s.FillFraction({-0.12, 0.0}, 0.01), 0.5, 0.1);
  EXPECT_NEAR(s.FillFraction({0.5, 0.5}, 0.01), 0.0, 1e-9);
  EXPECT_LT(s.BoundaryDistance({-0.12, 0.0}), 0.003);
}

TEST(TopmostVertexNear, PrefersTheHigherLayer) {
  Points mesh = FlatCloth();
  mesh(VertexIndex(1, 1), 2) = 0.01f;  // lifted neighbour of corner 0
  EXPECT_EQ(TopmostVertexNear(mesh, {-0.12, -0.12}, 0.015), VertexIndex(1, 1));
  EXPECT_EQ(TopmostVertexNear(mesh, {-0.12, -0.12}, 0.005), VertexIndex(0, 0));
  EXPECT_EQ(TopmostVertexNear(mesh, {-0.5, -0.5}, 0.005), VertexIndex(0, 0));  // nearest
}

}  // namespace refold::data
