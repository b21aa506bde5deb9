#include "estimate/point_grid.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/rng.h"

namespace refold::estimate {
namespace {

// The grid answers as the brute-force scan does within its radius, ties included, and says
// "none" beyond it: on a cloud with repeated points, negative coordinates and queries near and
// far from it.
TEST(PointGrid, MatchesTheBruteForceScanWithinItsRadius) {
  Rng rng(7);
  Points cloud(3000, 3);
  for (int q = 0; q < cloud.rows(); ++q) {
    for (int a = 0; a < 3; ++a) cloud(q, a) = static_cast<float>(rng.Uniform(-0.3, 0.3));
  }
  for (int q = 0; q < 200; ++q) cloud.row(2800 + q) = cloud.row(q * 7);  // ties: later copies
  const double radius = 0.03;
  const PointGrid grid(cloud, radius);
  const float r2 = static_cast<float>(radius * radius);
  int found = 0, none = 0, ties = 0;
  for (int k = 0; k < 5000; ++k) {
    Eigen::RowVector3f p;
    if (k % 5 == 0) {
      p = cloud.row(k % 3000);  // exactly on a point (some of them repeated)
      ties += (k % 3000) >= 2800 || ((k % 3000) % 7 == 0 && (k % 3000) / 7 < 200);
    } else {
      for (int a = 0; a < 3; ++a) p[a] = static_cast<float>(rng.Uniform(-0.5, 0.5));
    }
    const auto [want, want_d2] = NearestByScan(p, cloud);
    const auto [got, got_d2] = grid.Nearest(p);
    if (want_d2 <= r2) {
      EXPECT_EQ(got, want) << k;
      EXPECT_EQ(got_d2, want_d2) << k;
      ++found;
    } else {
      EXPECT_EQ(got, -1) << k;
      EXPECT_EQ(got_d2, std::numeric_limits<float>::infinity()) << k;
      ++none;
    }
  }
  EXPECT_GT(found, 1000);  // both branches were exercised
  EXPECT_GT(none, 500);
  EXPECT_GT(ties, 10);
}

// Points spread far beyond the radius (a stray point 100 m off) coarsen the grid, not its
// answers; queries off the grid find nothing.
TEST(PointGrid, FarSpreadPointsGiveTheSameAnswers) {
  Rng rng(3);
  Points cloud(501, 3);
  for (int q = 0; q < 500; ++q) {
    for (int a = 0; a < 3; ++a) cloud(q, a) = static_cast<float>(rng.Uniform(0, 0.2));
  }
  cloud.row(500) << 100.0f, -100.0f, 50.0f;
  const PointGrid grid(cloud, 0.01);
  for (int k = 0; k < 2000; ++k) {
    Eigen::RowVector3f p;
    for (int a = 0; a < 3; ++a) p[a] = static_cast<float>(rng.Uniform(-0.05, 0.25));
    if (k == 0) p << 100.001f, -100.0f, 50.0f;
    const auto [want, want_d2] = NearestByScan(p, cloud);
    const auto got = grid.Nearest(p);
    EXPECT_EQ(got.first, want_d2 <= 1e-4f ? want : -1) << k;
  }
  EXPECT_EQ(grid.Nearest(Eigen::RowVector3f(-5, -5, -5)).first, -1);
  EXPECT_EQ(grid.Nearest(Eigen::RowVector3f(100, -100, 50.005f)).first, 500);
}

// On a cloth-like sheet (points 4 mm apart, as FitToPoints' thinned clouds), where a query
// usually stops at the first ring of cells, the answers are still the scan's, ties included.
TEST(PointGrid, MatchesTheScanOnASheetWhereQueriesStopEarly) {
  Rng rng(5);
  Points cloud(60 * 60 + 100, 3);
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 60; ++j) {
      cloud.row(i * 60 + j) << 0.004f * i, 0.004f * j,
          static_cast<float>(0.01 * std::sin(0.2 * i) + rng.Uniform(0, 1e-4));
    }
  }
  for (int q = 0; q < 100; ++q) cloud.row(3600 + q) = cloud.row(q * 31);  // ties
  const PointGrid grid(cloud, 0.03);
  int found = 0;
  for (int k = 0; k < 4000; ++k) {
    Eigen::RowVector3f p = cloud.row(k % 3700);
    if (k % 4 != 0) {
      for (int a = 0; a < 3; ++a) p[a] += static_cast<float>(rng.Uniform(-0.02, 0.02));
    }
    const auto [want, want_d2] = NearestByScan(p, cloud);
    const auto [got, got_d2] = grid.Nearest(p);
    ASSERT_LE(want_d2, 0.03f * 0.03f);
    EXPECT_EQ(got, want) << k;
    EXPECT_EQ(got_d2, want_d2) << k;
    found += got == want;
  }
  EXPECT_EQ(found, 4000);
}

TEST(PointGrid, EmptyCloudsAndBadRadii) {
  const Points empty(0, 3);
  const PointGrid grid(empty, 0.01);
  EXPECT_EQ(grid.Nearest(Eigen::RowVector3f::Zero()).first, -1);
  EXPECT_EQ(NearestByScan(Eigen::RowVector3f::Zero(), empty).first, -1);
  EXPECT_THROWS_MESSAGE(PointGrid(empty, 0.0), std::invalid_argument,
                        "PointGrid: radius must be finite and > 0");
  EXPECT_THROWS_MESSAGE(PointGrid(empty, std::numeric_limits<double>::quiet_NaN()),
                        std::invalid_argument, "PointGrid: radius must be finite and > 0");
  Points bad = Points::Zero(2, 3);
  bad(1, 2) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROWS_MESSAGE(PointGrid(bad, 0.01), std::invalid_argument,
                        "PointGrid: the points must be finite");
}

}  // namespace
}  // namespace refold::estimate
