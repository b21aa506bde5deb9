#pragma once
// Table III (paper §VII-E): the predictor's error at horizons of 50, 100 and 200 frames on the
// test and training manipulations, beside two baselines ("nothing moves", "kinematic"), the
// time of one prediction, a rotation-equivariance check and a picture along one test
// manipulation (docs/predictor.md).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

namespace refold::eval {

struct PredictionEvalOptions {
  std::string model;         ///< predictor model folder
  std::string dataset;       ///< dataset directory (test and train splits)
  int train_examples = 300;  ///< training manipulations evaluated (paper: 300)
  int max_test = 0;          ///< cap on test manipulations (0: all)
  uint64_t seed = 1;         ///< seed of the start frames
  double angle_deg = 60;     ///< rotation (degrees about z) of the equivariance check
  /// InputError naming the flag.
  void Validate() const;
};

struct PredictionReport {
  /// table3.<50|100|200>.{test, train, time_ms, test_sd, test_median, train_sd,
  /// time_median_ms, test_nothing_moves, test_kinematic, paper}, rotation, along, the settings.
  nlohmann::json json;
  std::string markdown;       ///< the table in the paper's layout and the rotation check
  cv::Mat picture;            ///< true (top) and predicted (bottom) shapes along one manipulation
  std::string along_caption;  ///< the picture's caption
};

PredictionReport RunPredictionEval(const PredictionEvalOptions& options);

/// Writes STEM.json, STEM.md and STEM_along.png (linked from the Markdown, named in the
/// JSON's along.picture).
void WritePredictionReport(PredictionReport* report, const std::string& stem);

}  // namespace refold::eval
