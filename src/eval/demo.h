#pragma once
// `refold demo`'s experiment: one fold on the flat cloth run with and without correction and,
// when asked, once more through the paper's pipeline; the report (report.md, report.html) with
// the numbers, the outcomes, the Fig. 7 plot and the filmstrips, and each run's log.

#include <optional>
#include <string>
#include <vector>

#include "eval/fold.h"
#include "manip/manipulation.h"

namespace refold::eval {

struct DemoOptions {
  manip::Manipulation manipulation;
  /// The with / without correction runs' options (controller.correct is set per run) and
  /// the words that describe their estimate path in the report.
  FoldOptions fold;
  std::string estimate_name;
  /// The paper's-pipeline run's options, when it is wanted.
  std::optional<FoldOptions> paper;
  std::string models_dir;  ///< folder with vtm/ and predictor/
};

/// What RunDemo reports on stdout: the runs' labels and outcome errors (cloth lengths).
struct DemoSummary {
  std::vector<std::string> labels;
  std::vector<double> outcome_errors;
};

/// Runs the demo and writes its files into `out_dir` (which must exist).
DemoSummary RunDemo(const DemoOptions& options, const std::string& out_dir);

}  // namespace refold::eval
