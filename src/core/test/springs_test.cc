#include "core/springs.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace refold
