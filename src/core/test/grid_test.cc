#include "core/grid.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include "core/error.h"

namespace refold {

TEST(Grid, IndexingAndGeodesicCoordinates) {
  EXPECT_EQ(VertexIndex(0, 0), 0);
  EXPECT_EQ(VertexIndex(1, 0), 32);
  EXPECT_EQ(VertexIndex(31, 31), 1023);
  EXPECT_DOUBLE_EQ(Geodesic(VertexIndex(0, 31)).x(), -1.0);
  EXPECT_DOUBLE_EQ(Geodesic(VertexIndex(0, 31)).y(), 1.0);
  EXPECT_NEAR(GeodesicCoord(1), -1.0 + 2.0 / 31.0, 1e-15);
}

TEST(Grid, FlatClothSpansTheSideAlongUandV) {
  Points flat = FlatCloth();
  EXPECT_FLOAT_EQ(flat(VertexIndex(0, 0), 0), -0.12f);
  EXPECT_FLOAT_EQ(flat(VertexIndex(31, 0), 0), 0.12f);  // u runs along x
  EXPECT_FLOAT_EQ(flat(VertexIndex(0, 31), 1), 0.12f);  // v runs along y
  EXPECT_FLOAT_EQ(flat.col(2).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_NEAR(flat(VertexIndex(1, 0), 0) - flat(VertexIndex(0, 0), 0), 0.24 / 31, 1e-7);
}

TEST(Grid, NearestVertexRoundsAndRejectsOutsidePoints) {
  EXPECT_EQ(NearestVertex(-1, -1), 0);
  EXPECT_EQ(NearestVertex(1, -1), VertexIndex(31, 0));
  EXPECT_EQ(NearestVertex(GeodesicCoord(5) + 0.01, GeodesicCoord(7) - 0.01), VertexIndex(5, 7));
  EXPECT_THROWS_MESSAGE(NearestVertex(1.2, 0), InputError,
                        "geodesic point (1.2, 0) is outside the cloth [-1, 1]^2");
  EXPECT_THROWS_MESSAGE(NearestVertex(0, std::nan("")), InputError,
                        "geodesic point (0, nan) is outside the cloth");
}

TEST(Grid, NearestMeshVertexSkipsTheExcludedOne) {
  const Points flat = FlatCloth();
  const int corner = VertexIndex(0, 0);
  const Eigen::Vector3d near_corner = flat.row(corner).cast<double>().transpose() +
                                      Eigen::Vector3d(0.001, 0.0005, 0.01);
  EXPECT_EQ(NearestMeshVertex(flat, near_corner), corner);
  // without the corner, its neighbour along the first grid axis (7.7 mm away, the nearer one)
  EXPECT_EQ(NearestMeshVertex(flat, near_corner, corner), VertexIndex(1, 0));
  EXPECT_EQ(NearestMeshVertex(Points(0, 3), near_corner), -1);
}

TEST(Grid, FacesCoverEachCellOnceCounterClockwise) {
  const auto& faces = GridFaces();
  ASSERT_EQ(faces.size(), 2u * 31 * 31);
  Points flat = FlatCloth();
  double area = 0;
  for (const auto& f : faces) {
    Eigen::Vector3f a = flat.row(f[0]), b = flat.row(f[1]), c = flat.row(f[2]);
    float z = (b - a).cross(c - a).z();
    EXPECT_GT(z, 0);
    area += 0.5 * z;
  }
  EXPECT_NEAR(area, 0.24 * 0.24, 1e-6);
}

TEST(Grid, CheckGridMeshNamesTheProblem) {
  Points small(10, 3);
  small.setZero();
  try {
    CheckGridMesh(small, "x.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x.ply"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("10 vertices"), std::string::npos);
  }
  Points flat = FlatCloth();
  flat(17, 1) = std::nanf("");
  EXPECT_THROWS_MESSAGE(CheckGridMesh(flat, "m"), InputError, "m: point 17 is not finite");
}

TEST(Grid, CheckGridMeshRejectsAbsurdCoordinates) {
  Points far = FlatCloth();
  far(17, 0) = 1e30f;
  try {
    CheckGridMesh(far, "big.ply");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("big.ply: vertex 17"), std::string::npos) << e.what();
  }
  EXPECT_THROWS_MESSAGE(CheckGridMesh(FlatCloth() * 1e5f, "m"), InputError,
                        "vertex 0 has a coordinate of 12000 m");  // centimetres as metres, and worse
  EXPECT_NO_THROW(CheckGridMesh(FlatCloth() * 30.0f, "m"));         // 7.2 m: large, still a cloth
}

}  // namespace refold
