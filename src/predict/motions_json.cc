#include "predict/motions_json.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace refold::predict {
namespace {

// Bounds of a motions file (docs/reliability.md). 10,000 frames is 400 s, 60 times the longest
// random manipulation; 0.5 m per 0.04 s frame is 200 times the gripper's speed. Beyond them a
// file asks the simulator and the predictor for gigabytes of frames or for a runaway hand.
constexpr size_t kMaxMotionFrames = 10000;
constexpr double kMaxMotionPerFrame = 0.5;
constexpr uint64_t kMaxMotionsBytes = 16ull << 20;

}  // namespace

MotionsFile ReadMotionsJson(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadInputFile(path, kMaxMotionsBytes, "motions JSON file"));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON");
  }
  MotionsFile out;
  const nlohmann::json* rows = &j;
  if (j.is_object()) {
    if (!j.contains("motions")) throw InputError(path + ": no \"motions\" array");
    rows = &j["motions"];
  }
  if (!rows->is_array() || rows->empty()) throw InputError(path + ": motions must be a non-empty array");
  if (rows->size() > kMaxMotionFrames) {
    throw InputError(path + ": " + std::to_string(rows->size()) + " frames of motions, more than " +
                     std::to_string(kMaxMotionFrames));
  }
  for (size_t f = 0; f < rows->size(); ++f) {
    const auto& r = (*rows)[f];
    std::vector<double> v;
    auto number = [&](const nlohmann::json& x) {
      if (x.is_null()) return std::nan("");  // JSON has no NaN: null reads as NaN
      if (!x.is_number()) throw InputError(path + ": frame " + std::to_string(f) + ": not a number");
      return x.get<double>();
    };
    if (r.is_array() && r.size() == 2 && r[0].is_array()) {
      for (const auto& hand : r) {
        if (!hand.is_array() || hand.size() != 3) {
          throw InputError(path + ": frame " + std::to_string(f) + ": a hand needs 3 values");
        }
        for (const auto& x : hand) v.push_back(number(x));
      }
    } else if (r.is_array()) {
      for (const auto& x : r) v.push_back(number(x));
    }
    if (v.size() != 6) {
      throw InputError(path + ": frame " + std::to_string(f) + " has " + std::to_string(v.size()) +
                       " values, expected 6 (hand 0 dx dy dz, hand 1 dx dy dz)");
    }
    for (size_t k = 0; k < 6; ++k) {
      if (!std::isfinite(v[k])) {
        throw InputError(path + ": frame " + std::to_string(f) + " has a non-finite motion");
      }
      if (std::abs(v[k]) > kMaxMotionPerFrame) {
        throw InputError(path + ": frame " + std::to_string(f) + " moves a hand " +
                         std::to_string(std::abs(v[k])) + " m in one frame, more than " +
                         std::to_string(kMaxMotionPerFrame) + " m");
      }
    }
    out.motions.push_back({Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5])});
  }
  if (j.is_object() && j.contains("settle_frames")) {
    const auto& s = j["settle_frames"];
    const long rows_n = static_cast<long>(out.motions.size());
    if (!s.is_number_integer() || s.get<long>() < 0 || s.get<long>() > rows_n) {
      throw InputError(path + ": settle_frames must be an integer in [0, " +
                       std::to_string(rows_n) + "] (the zero rows at the end of the motions)");
    }
    out.settle_frames = s.get<int>();
  }
  return out;
}

nlohmann::json MotionsJson(const HandMotions& motions, int settle_frames) {
  const int rows = static_cast<int>(motions.size());
  if (settle_frames < 0 || settle_frames > rows) {
    throw std::invalid_argument("MotionsJson: settle_frames " + std::to_string(settle_frames) +
                                " outside [0, " + std::to_string(rows) + "]");
  }
  nlohmann::json j;
  j["motion_frames"] = rows - settle_frames;
  j["settle_frames"] = settle_frames;
  auto& out = j["motions"] = nlohmann::json::array();
  for (const auto& f : motions) {
    out.push_back({f[0].x(), f[0].y(), f[0].z(), f[1].x(), f[1].y(), f[1].z()});
  }
  return j;
}

}  // namespace refold::predict
