#pragma once
// Summary statistics of a sample, as the reports print them.

#include <nlohmann/json.hpp>
#include <vector>

namespace refold {

struct Summary {
  double mean = 0, std = 0, median = 0;  ///< std: the sample standard deviation (n - 1)
  long n = 0;
};

/// Of `v` (all zero when empty).
Summary Summarize(std::vector<double> v);

/// {"mean", "std", "median", "n"}.
nlohmann::json ToJson(const Summary& s);

}  // namespace refold
