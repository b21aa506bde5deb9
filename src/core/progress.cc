#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace refold {

Progress::Progress(std::string label, long total, std::string unit, double log_every_s)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      log_every_s_(log_every_s),
      tty_(isatty(STDERR_FILENO)) {}

void Progress::Update(long done, double rate_count, const std::string& extra) {
  const double now = started_.Seconds();
  if (now - last_print_s_ < (tty_ ? 0.2 : log_every_s_)) return;
  last_print_s_ = now;
  Print(done, rate_count, extra, false);
}

void Progress::Finish(const std::string& extra) { Print(total_, -1, extra, true); }

void Progress::Print(long done, double rate_count, const std::string& extra, bool final) {
  double elapsed = started_.Seconds();
  double count = rate_count >= 0 ? rate_count : static_cast<double>(done);
  double rate = elapsed > 0 ? count / elapsed : 0;
  char eta[32] = "?";
  if (total_ > 0 && done > 0 && !final) {
    double left = elapsed * (total_ - done) / done;
    std::snprintf(eta, sizeof eta, "%dm%02ds", static_cast<int>(left) / 60, static_cast<int>(left) % 60);
  }
  char line[512];
  if (total_ > 0) {
    std::snprintf(line, sizeof line, "%s %ld/%ld (%.0f%%)  %.1f %s/s  %s %s  %s", label_.c_str(),
                  done, total_, 100.0 * done / total_, rate, unit_.c_str(),
                  final ? "took" : "ETA", final ? "" : eta, extra.c_str());
  } else {
    std::snprintf(line, sizeof line, "%s %ld  %.1f %s/s  %s", label_.c_str(), done, rate,
                  unit_.c_str(), extra.c_str());
  }
  if (final) {
    std::fprintf(stderr, "%s%s %.1fs\n", tty_ ? "\r\033[K" : "", line, elapsed);
  } else if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", line);
  } else {
    std::fprintf(stderr, "%s\n", line);
  }
  std::fflush(stderr);
}

}  // namespace refold
