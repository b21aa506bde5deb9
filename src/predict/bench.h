#pragma once
// Speed of the predictor on this machine (`refold bench predict`, bench/predict_bench.cc):
// the 100-frame prediction of the final shape at batch 1 (Table III's 10.8 ms), and one
// forward + backward through a 200-frame trajectory at batch 1 and 32 (what bounds correction).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "predict/config.h"

namespace refold::predict {

struct BenchResult {
  std::string preset;
  std::string name;   ///< "final100_b1", "grad200_b1", "grad200_b32", ...
  int frames = 0, batch = 0;
  double median_ms = 0, min_ms = 0;
  int reps = 0;
};

/// Times `reps` runs (after one warm-up) of each case for `config` (random weights: speed does
/// not depend on them).
std::vector<BenchResult> BenchPredictor(const PredictorConfig& config, int reps);

class Predictor;
/// The same cases for a given (e.g. trained, loaded) predictor, labelled `label`.
std::vector<BenchResult> BenchPredictor(Predictor& predictor, const std::string& label, int reps);

nlohmann::json ToJson(const std::vector<BenchResult>& results);

}  // namespace refold::predict
