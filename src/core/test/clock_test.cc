#include "core/clock.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

#include "core/test/expect_throws_message.h"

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
  EXPECT_THROWS_MESSAGE(clock.Advance(-1), std::invalid_argument,
                        "SimulatedClock::Advance: seconds must be finite and >= 0");
  EXPECT_THROWS_MESSAGE(clock.Advance(std::numeric_limits<double>::quiet_NaN()),
                        std::invalid_argument, "SimulatedClock::Advance: seconds must be finite and >= 0");
  EXPECT_EQ(clock.Now(), 0.0);
}

TEST(WallClock, NeverGoesBack) {
  const double a = WallClock().Now();
  const double b = WallClock().Now();
  EXPECT_GE(b, a);
}

}  // namespace
}  // namespace refold
