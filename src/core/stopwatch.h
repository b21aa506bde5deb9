#pragma once
// Wall time since a start, for the timings that logs and reports record and the time limits of
// the optimizers.

#include <chrono>

namespace refold {

class Stopwatch {
 public:
  /// Seconds since construction.
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace refold
