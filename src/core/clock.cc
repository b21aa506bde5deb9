#include "core/clock.h"

#include <time.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace refold {
namespace {

class SteadyClock : public Clock {
 public:
  double Now() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
};

}  // namespace

const Clock& WallClock() {
  static const SteadyClock clock;
  return clock;
}

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void SimulatedClock::Advance(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) {
    throw std::invalid_argument("SimulatedClock::Advance: seconds must be finite and >= 0");
  }
  now_ += seconds;
}

}  // namespace refold
