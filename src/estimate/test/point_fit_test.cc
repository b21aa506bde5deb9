#include "estimate/point_fit.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <cmath>
#include <map>

#include "core/error.h"
#include "core/metrics.h"
#include "core/rng.h"
#include "estimate/test/test_shapes.h"

namespace refold::estimate {
namespace {

// What a depth camera straight above sees of `mesh` (world): the top surface at the centres of
// a fixed XY pixel grid (`pixel` m), each grid cell of the mesh rasterized as two triangles
// with a z-buffer, with N(0, noise) m on each coordinate.
Points OverheadView(const Points& mesh, double noise = 0.0, uint64_t seed = 1,
                    double pixel = 0.002) {
  std::map<std::pair<int, int>, Eigen::RowVector3f> top;
  auto raster = [&](const Eigen::RowVector3f& a, const Eigen::RowVector3f& b,
                    const Eigen::RowVector3f& c) {
    const double x0 = std::min({a[0], b[0], c[0]}), x1 = std::max({a[0], b[0], c[0]});
    const double y0 = std::min({a[1], b[1], c[1]}), y1 = std::max({a[1], b[1], c[1]});
    const double det = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
    if (std::abs(det) < 1e-12) return;
    for (int i = static_cast<int>(std::floor(x0 / pixel)); i <= std::ceil(x1 / pixel); ++i) {
      for (int j = static_cast<int>(std::floor(y0 / pixel)); j <= std::ceil(y1 / pixel); ++j) {
        const double x = (i + 0.5) * pixel, y = (j + 0.5) * pixel;
        const double l1 = ((b[1] - c[1]) * (x - c[0]) + (c[0] - b[0]) * (y - c[1])) / det;
        const double l2 = ((c[1] - a[1]) * (x - c[0]) + (a[0] - c[0]) * (y - c[1])) / det;
        const double l3 = 1 - l1 - l2;
        if (l1 < 0 || l2 < 0 || l3 < 0) continue;
        const Eigen::RowVector3f p(static_cast<float>(x), static_cast<float>(y),
                                   static_cast<float>(l1 * a[2] + l2 * b[2] + l3 * c[2]));
        auto it = top.find({i, j});
        if (it == top.end() || it->second[2] < p[2]) top[{i, j}] = p;
      }
    }
  };
  for (int i = 0; i + 1 < kGrid; ++i) {
    for (int j = 0; j + 1 < kGrid; ++j) {
      const Eigen::RowVector3f a = mesh.row(VertexIndex(i, j)), b = mesh.row(VertexIndex(i + 1, j)),
                               c = mesh.row(VertexIndex(i, j + 1)),
                               d = mesh.row(VertexIndex(i + 1, j + 1));
      raster(a, b, d);
      raster(a, d, c);
    }
  }
  Rng rng(seed);
  Points out(top.size(), 3);
  int k = 0;
  for (const auto& [key, p] : top) {
    out.row(k) = p;
    if (noise > 0) {
      for (int c = 0; c < 3; ++c) out(k, c) += static_cast<float>(rng.Normal(0, noise));
    }
    ++k;
  }
  return out;
}

const SyntheticView kOverhead = [](const Points& mesh) { return OverheadView(mesh); };

Points Moved(Points mesh, float dx, float dy) {
  mesh.col(0).array() += dx;
  mesh.col(1).array() += dy;
  return mesh;
}

TEST(FitToPoints, TakesUpWhatThePriorMissed) {
  // the world's cloth lies 4 mm and 2 mm off where the model put it (a pushed table, between
  // two checks)
  const Points prior = FlatCloth(), truth = Moved(FlatCloth(), 0.004f, 0.002f);
  const PointFitResult r = FitToPoints(prior, OverheadView(truth, 0.0005), {}, kOverhead);
  const double before = MeanVertexError(prior, truth), after = MeanVertexError(r.mesh, truth);
  EXPECT_LT(after, 0.4 * before) << before << " -> " << after;
  EXPECT_LT(r.distance_after, r.distance_before);
}

TEST(FitToPoints, LeavesAMeshThatIsRightWhereItIs) {
  const Points prior = testing::BentCloth();
  const PointFitResult r = FitToPoints(prior, OverheadView(prior, 0.0005), {}, kOverhead);
  // about the sensor noise (0.5 mm per coordinate) on average, in cloth lengths of 0.24 m
  EXPECT_LT(MeanVertexError(r.mesh, prior), 0.0006 / kClothSide) << MeanVertexError(r.mesh, prior);
}

TEST(FitToPoints, AnAcceptRatioKeepsARightPriorAndStillTakesUpAMiss) {
  PointFitOptions gated, any;
  gated.accept_ratio = 0.75;
  any.accept_ratio = 1;
  // a right prior: a fit that takes any gain moves it by the noise, the gated one leaves it
  const Points right = testing::BentCloth();
  const Points noisy = OverheadView(right, 0.0005);
  const PointFitResult loose = FitToPoints(right, noisy, {}, kOverhead, any);
  const PointFitResult kept = FitToPoints(right, noisy, {}, kOverhead, gated);
  EXPECT_FALSE(loose.kept_prior);
  EXPECT_GT(loose.residual_after, gated.accept_ratio * loose.residual_before);  // noise only
  EXPECT_TRUE(kept.kept_prior);
  EXPECT_EQ(kept.mesh, right);
  EXPECT_EQ(kept.residual_after, kept.residual_before);
  // a prior 4 mm and 2 mm off: the points say so clearly, and the fit is taken as before
  const Points truth = Moved(FlatCloth(), 0.004f, 0.002f);
  const PointFitResult moved = FitToPoints(FlatCloth(), OverheadView(truth, 0.0005), {}, kOverhead, gated);
  EXPECT_FALSE(moved.kept_prior);
  EXPECT_LT(MeanVertexError(moved.mesh, truth), 0.4 * MeanVertexError(FlatCloth(), truth));
  gated.accept_ratio = 0;
  EXPECT_THROWS_MESSAGE(FitToPoints(right, noisy, {}, kOverhead, gated), std::invalid_argument,
                        "PointFitOptions.accept_ratio must be in (0, 1]");
}

TEST(FitToPoints, HiddenVerticesFollowTheirSeenNeighbours) {
  // a half fold whose flap hides the base under it; the whole cloth has moved 4 mm
  const Points prior = testing::FoldedCloth(), truth = Moved(testing::FoldedCloth(), 0.004f, 0.0f);
  const PointFitResult r = FitToPoints(prior, OverheadView(truth, 0.0005), {}, kOverhead);
  double before = 0, after = 0;
  int hidden = 0;
  for (int v = 0; v < kVertices; ++v) {
    if (truth(v, 2) > 0.001f || truth(v, 0) < -0.1f) continue;  // the base under the flap
    before += (prior.row(v) - truth.row(v)).norm();
    after += (r.mesh.row(v) - truth.row(v)).norm();
    ++hidden;
  }
  ASSERT_GT(hidden, 100);
  EXPECT_LT(after, 0.5 * before) << before / hidden << " -> " << after / hidden << " m";
}

TEST(FitToPoints, HeldVerticesStayWithTheirGrippers) {
  const Points prior = FlatCloth(), truth = Moved(FlatCloth(), 0.005f, 0.0f);
  const int held = VertexIndex(0, 0);
  const Eigen::Vector3d gripper = prior.row(held).cast<double>().transpose();  // did not move
  const PointFitResult r = FitToPoints(prior, OverheadView(truth), {{held, gripper}}, kOverhead);
  EXPECT_LT((r.mesh.row(held).cast<double>().transpose() - gripper).norm(), 1e-6);
  EXPECT_GT((r.mesh.row(VertexIndex(31, 31)) - prior.row(VertexIndex(31, 31))).norm(), 0.003f);
}

TEST(FitToPoints, NamesWhatIsWrongWithItsInput) {
  const Points flat = FlatCloth(), seen = OverheadView(flat);
  auto message = [&](const Points& prior, const Points& pts, const std::vector<Pin>& pins) {
    try {
      FitToPoints(prior, pts, pins, kOverhead);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(flat, Points(0, 3), {}).find("empty"), std::string::npos);
  Points nan = seen;
  nan(5, 1) = std::nanf("");
  EXPECT_NE(message(flat, nan, {}).find("NaN"), std::string::npos);
  EXPECT_NE(message(Points(10, 3), seen, {}).find("1024"), std::string::npos);
  EXPECT_NE(message(flat, seen, {{2000, Eigen::Vector3d::Zero()}}).find("2000"), std::string::npos);
  PointFitOptions bad;
  bad.rounds = 0;
  EXPECT_THROWS_MESSAGE(FitToPoints(flat, seen, {}, kOverhead, bad), std::invalid_argument,
                        "PointFitOptions.rounds must be >= 1");
}

}  // namespace
}  // namespace refold::estimate
