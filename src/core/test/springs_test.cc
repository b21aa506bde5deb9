#include "core/springs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>

#include "core/rng.h"
#include "core/test/expect_throws_message.h"

namespace refold {

TEST(Springs, CountsAndRestLengthsOnTheFlatCloth) {
  auto springs = GridSprings();
  int n[3] = {0, 0, 0};
  const double h = 0.24 / 31;
  for (const Spring& s : springs) {
    ++n[static_cast<int>(s.type)];
    EXPECT_LT(s.a, s.b);
    double want = s.type == SpringType::kStretch ? h : s.type == SpringType::kShear ? h * std::sqrt(2.0) : 2 * h;
    EXPECT_NEAR(s.rest, want, 1e-7);
  }
  EXPECT_EQ(n[0], 2 * 32 * 31);
  EXPECT_EQ(n[1], 2 * 31 * 31);
  EXPECT_EQ(n[2], 2 * 32 * 30);
}

TEST(Springs, NoDuplicates) {
  auto springs = GridSprings();
  std::set<std::pair<int, int>> seen;
  for (const Spring& s : springs) EXPECT_TRUE(seen.insert({s.a, s.b}).second);
}

// Projects one spring back to its rest length, as a Gauss-Seidel sweep does.
void Project(const Spring& sp, Points* mesh) {
  Points& m = *mesh;
  const Eigen::RowVector3f d = m.row(sp.b) - m.row(sp.a);
  const float len = d.norm();
  const Eigen::RowVector3f fix = 0.5f * (len - sp.rest) / len * d;
  m.row(sp.a) += fix;
  m.row(sp.b) -= fix;
}

// A sweep in SweepOrder's waves gives the list order's result to the bit, forwards and
// backwards (an order that let two springs sharing a vertex trade places would not), and it
// holds every spring once.
TEST(Springs, ASweepInWavesEqualsTheListOrdersBitForBit) {
  const std::vector<Spring> springs = GridSprings();
  Rng rng(3);
  Points start = FlatCloth();
  for (int v = 0; v < kVertices; ++v) {
    for (int c = 0; c < 3; ++c) start(v, c) += static_cast<float>(rng.Uniform(-0.004, 0.004));
  }
  for (const bool forwards : {true, false}) {
    const std::vector<int> order = SweepOrder(springs, forwards);
    ASSERT_EQ(order.size(), springs.size());
    EXPECT_EQ(std::set<int>(order.begin(), order.end()).size(), springs.size());
    Points listed = start, waves = start;
    const int n = static_cast<int>(springs.size());
    for (int k = 0; k < n; ++k) Project(springs[forwards ? k : n - 1 - k], &listed);
    for (const int k : order) Project(springs[k], &waves);
    EXPECT_EQ((listed - waves).cwiseAbs().maxCoeff(), 0.0f) << forwards;
    // the waves do reorder: the list order is not what comes back
    std::vector<int> list(n);
    for (int k = 0; k < n; ++k) list[k] = forwards ? k : n - 1 - k;
    EXPECT_NE(order, list);
  }
  std::vector<Spring> bad = springs;
  bad[7].b = kVertices;
  EXPECT_THROWS_MESSAGE(SweepOrder(bad, true), std::invalid_argument,
                        "SweepOrder: a spring's vertex is not in the grid");
}

}  // namespace refold
