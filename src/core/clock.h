#pragma once
// Where time comes from. Code that measures or schedules by time takes a Clock instead of
// reading the wall clock: a robot and the benchmarks run on WallClock(); tests run the
// realtime controller on a SimulatedClock, which moves only when told, so their results do
// not depend on how fast or loaded the machine is.

namespace refold {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Seconds since a fixed, arbitrary origin; never decreases.
  virtual double Now() const = 0;
};

/// The monotonic wall clock (std::chrono::steady_clock).
const Clock& WallClock();

/// A clock that stands still until Advance: fakes in tests advance it by what their work
/// would have taken.
class SimulatedClock : public Clock {
 public:
  double Now() const override { return now_; }
  /// Moves the clock on by `seconds` (>= 0; std::invalid_argument otherwise).
  void Advance(double seconds);

 private:
  double now_ = 0;
};

/// CPU seconds the calling thread has used (CLOCK_THREAD_CPUTIME_ID): its own work, whatever
/// else the process or the machine runs beside it (std::clock() would count the other threads
/// of the process, e.g. a second evaluation run of `--jobs 2`).
double ThreadCpuSeconds();

/// Seconds since construction on `clock`, for the timings that logs and reports record and
/// the optimizers' time limits.
class Stopwatch {
 public:
  explicit Stopwatch(const Clock& clock = WallClock()) : clock_(&clock), start_(clock.Now()) {}
  double Seconds() const { return clock_->Now() - start_; }
  double Milliseconds() const { return 1000 * Seconds(); }

 private:
  const Clock* clock_;
  double start_;
};

}  // namespace refold
