#pragma once
// A progress line for long jobs on stderr: done/total, rate, ETA. Redraws in place on a
// terminal; prints a line every `log_every_s` seconds otherwise (logs stay readable).

#include <string>

#include "core/clock.h"

namespace refold {

class Progress {
 public:
  /// `unit` names what the rate counts (e.g. "frames"); `total` may be 0 when unknown.
  Progress(std::string label, long total, std::string unit = "items", double log_every_s = 10.0);
  /// Reports `done` items finished so far and, optionally, `rate_count` units (e.g. frames)
  /// processed so far for the rate.
  void Update(long done, double rate_count = -1, const std::string& extra = "");
  void Finish(const std::string& extra = "");

 private:
  void Print(long done, double rate_count, const std::string& extra, bool final);
  std::string label_, unit_;
  long total_;
  double log_every_s_;
  bool tty_;
  Stopwatch started_;
  double last_print_s_ = -3600;  ///< started_'s reading at the last line printed
};

}  // namespace refold
