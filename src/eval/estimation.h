#pragma once
// Tables I and II (paper §VII-D): the VtM net's mesh estimation error (mu and refined) on the
// main set, its first step and single-step material test sets, beside two baselines (the flat
// cloth, the training set's mean shape); the seam sweep (the flat and a folded cloth turned
// through a quarter turn); estimation and refinement time; the Fig. 6 examples
// (docs/estimation.md).

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "estimate/estimator.h"

namespace refold::eval {

struct EstimationEvalOptions {
  std::string model;                   ///< VtM model folder
  std::string dataset;                 ///< dataset with test and train splits
  /// single-step material test sets (datasets; named by their meta.json material)
  std::vector<std::string> materials;
  int every = 1;                       ///< evaluate every K-th frame of each sequence (paper: 1)
  int sequences = 100;                 ///< sequences per split (paper: 100)
  int examples = 3;                    ///< Fig. 6 example rows
  /// also keep one row per evaluated frame (EstimationReport::frames_csv), for analyses of
  /// where the error is
  bool per_frame = false;
  estimate::EstimatorOptions estimator;  ///< refinement and tracker settings
  /// InputError naming the flag.
  void Validate() const;
};

struct EstimationReport {
  /// table1.<set>.<mu|refined|flat_cloth|mean_shape>.<test|train> and table2.<set>.
  /// <estimation_ms|refinement_ms> ({mean, std, median, n}; errors in cloth lengths, min over
  /// the 8 labelings), heading_sweep, frames, the settings, wall_s.
  nlohmann::json json;
  std::string markdown;                ///< the tables in the paper's layout
  cv::Mat figure;                      ///< Fig. 6 rows (empty without examples)
  /// with per_frame: CSV, a header and one row per frame: set, split, sequence, frame, the
  /// frame's manipulation k and its first and last frame, hands holding, visible vertices (of
  /// 1024, from the synthesized camera), mu and refined error (cloth lengths)
  std::string frames_csv;
};

/// Runs the evaluation (minutes to hours: one progress line per set on stderr).
EstimationReport RunEstimationEval(const EstimationEvalOptions& options);

/// Writes PREFIX.json, PREFIX.md, with a figure PREFIX-fig6.png (linked from the Markdown and
/// named in the JSON's "figure") and with frames_csv PREFIX-frames.csv.
void WriteEstimationReport(EstimationReport* report, const std::string& prefix);

}  // namespace refold::eval
