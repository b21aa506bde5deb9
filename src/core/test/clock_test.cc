#include "core/clock.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <thread>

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

// Spins until the calling thread has used `seconds` of CPU; returns a value the optimizer
// cannot drop.
double Spin(double seconds) {
  const double start = ThreadCpuSeconds();
  double x = 0;
  while (ThreadCpuSeconds() - start < seconds) {
    for (int k = 0; k < 10000; ++k) x += 1e-9 * k;
  }
  return x;
}

TEST(ThreadCpuSeconds, CountsTheCallingThreadsWorkAndNotAnothers) {
  const double mine0 = ThreadCpuSeconds();
  double theirs = 0, sink = 0;
  std::thread worker([&] {
    const double t0 = ThreadCpuSeconds();
    sink = Spin(0.2);
    theirs = ThreadCpuSeconds() - t0;
  });
  worker.join();  // this thread blocks meanwhile
  const double mine = ThreadCpuSeconds() - mine0;
  EXPECT_GE(theirs, 0.2);
  EXPECT_LT(mine, 0.05) << sink;  // the worker's 0.2 s are not this thread's
  const double before = ThreadCpuSeconds();
  sink += Spin(0.05);
  EXPECT_GE(ThreadCpuSeconds() - before, 0.05) << sink;
}

}  // namespace
}  // namespace refold
