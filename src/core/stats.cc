#include "core/stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace refold {

Summary Summarize(std::vector<double> v) {
  Summary s;
  s.n = static_cast<long>(v.size());
  if (v.empty()) return s;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / (v.size() - 1)) : 0.0;
  std::sort(v.begin(), v.end());
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  return s;
}

nlohmann::json ToJson(const Summary& s) {
  return {{"mean", s.mean}, {"std", s.std}, {"median", s.median}, {"n", s.n}};
}

}  // namespace refold
