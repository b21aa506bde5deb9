#pragma once
// Whole numbers from JSON read with a range check: nlohmann's get<int>() narrows 10^12 to a
// small or negative int (and a float beyond int's range is undefined behaviour), so a config
// field read with it can pass any later check.

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"

namespace refold {

/// `v` as an int in [lo, hi]; InputError "`what` must be a whole number in [lo, hi]" otherwise.
inline int JsonInt(const nlohmann::json& v, int lo, int hi, const std::string& what) {
  const double d = v.is_number() ? v.get<double>() : std::nan("");
  if (!(d >= lo && d <= hi) || d != std::floor(d)) {
    throw InputError(what + " must be a whole number in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  }
  return static_cast<int>(d);
}

/// A JSON array of ints, each in [lo, hi] (at most `max_size` of them).
inline std::vector<int> JsonInts(const nlohmann::json& v, int lo, int hi,
                                 size_t max_size, const std::string& what) {
  if (!v.is_array() || v.size() > max_size) {
    throw InputError(what + " must be an array of at most " + std::to_string(max_size) +
                     " whole numbers");
  }
  std::vector<int> out;
  for (size_t i = 0; i < v.size(); ++i) {
    out.push_back(JsonInt(v[i], lo, hi, what + "[" + std::to_string(i) + "]"));
  }
  return out;
}

}  // namespace refold
