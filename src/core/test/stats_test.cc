#include "core/stats.h"

#include <gtest/gtest.h>

#include <cmath>

namespace refold {
namespace {

TEST(Summarize, MeanSampleDeviationAndMedian) {
  // mean 2.5, squared deviations 2.25 + 0.25 + 0.25 + 2.25 = 5 over n - 1 = 3
  const Summary s = Summarize({4, 1, 3, 2});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(5.0 / 3.0));
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(Summarize({5, 1, 3}).median, 3.0);
}

TEST(Summarize, OneAndNoValues) {
  const Summary one = Summarize({7});
  EXPECT_EQ(one.std, 0.0);
  EXPECT_EQ(one.median, 7.0);
  const Summary none = Summarize({});
  EXPECT_EQ(none.n, 0);
  EXPECT_EQ(none.mean, 0.0);
  EXPECT_EQ(ToJson(none)["n"], 0);
}

}  // namespace
}  // namespace refold
