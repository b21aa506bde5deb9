#include "core/clock.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace refold {
namespace {

TEST(SimulatedClock, MovesOnlyWhenAdvanced) {
  SimulatedClock clock;
  const Stopwatch watch(clock);
  EXPECT_EQ(watch.Seconds(), 0.0);
  clock.Advance(0.25);
  clock.Advance(0.5);
  EXPECT_DOUBLE_EQ(watch.Seconds(), 0.75);
  EXPECT_DOUBLE_EQ(watch.Milliseconds(), 750.0);
  const Stopwatch later(clock);
  clock.Advance(1);
  EXPECT_DOUBLE_EQ(later.Seconds(), 1.0);
  EXPECT_DOUBLE_EQ(watch.Seconds(), 1.75);
}

TEST(SimulatedClock, RefusesNegativeAndNonFiniteSteps) {
  SimulatedClock clock;
  EXPECT_THROW(
      {
        try {
          clock.Advance(-1);
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "SimulatedClock::Advance: seconds must be finite and >= 0");
          throw;
        }
      },
      std::invalid_argument);
  EXPECT_THROW(clock.Advance(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_EQ(clock.Now(), 0.0);
}

TEST(WallClock, NeverGoesBack) {
  const double a = WallClock().Now();
  const double b = WallClock().Now();
  EXPECT_GE(b, a);
}

}  // namespace
}  // namespace refold
