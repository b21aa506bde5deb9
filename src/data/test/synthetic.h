#pragma once
// A valid Sequence without a simulator, for the storage tests: the flat cloth with noise, the
// hands following PlanTrajectory's arcs, spans per core/sequence.h.

#include <cmath>
#include <limits>

#include "core/rng.h"
#include "core/sequence.h"
#include "manip/manipulation.h"

namespace refold::testing {

inline Sequence SyntheticSequence(uint64_t seed, int manipulations = 2, double speed = 0.35) {
  Rng rng(seed, 7);
  Sequence s;
  Points mesh = FlatCloth();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto push_frame = [&](const Points& p, std::array<int, 2> g, std::array<Eigen::Vector3d, 2> h,
                        std::array<Eigen::Vector3d, 2> mo) {
    s.positions.insert(s.positions.end(), p.data(), p.data() + kVertices * 3);
    for (int k = 0; k < 2; ++k) {
      s.grasped.push_back(static_cast<int16_t>(g[k]));
      for (int i = 0; i < 3; ++i) {
        s.hands.push_back(g[k] >= 0 ? static_cast<float>(h[k][i]) : nan);
        s.motions.push_back(static_cast<float>(mo[k][i]));
      }
    }
    s.table.push_back(0.0f);
    s.table.push_back(static_cast<float>(0.001 * rng.Uniform()));
  };
  int frame = 0;
  for (int k = 0; k < manipulations; ++k) {
    manip::Manipulation m;
    m.g1 = {-1.0, -1.0 + 2.0 * k / 31.0};
    if (k % 2 == 0) m.g2 = {-1.0, 1.0};
    m.d = {0.8 + 0.1 * k, 0.2};
    manip::ArcOptions opt;
    opt.speed = speed;
    manip::Trajectory t = manip::PlanTrajectory(m, mesh, opt);
    s.manipulations.push_back({static_cast<float>(m.g1.x()), static_cast<float>(m.g1.y()),
                               static_cast<float>(m.g2.x()), static_cast<float>(m.g2.y()),
                               static_cast<float>(m.d.x()), static_cast<float>(m.d.y())});
    s.spans.push_back({frame, frame + t.TotalFrames()});
    // frame `first` is pushed by this manipulation (for k > 0 it replaces the previous last frame)
    if (k > 0) {
      s.positions.resize(s.positions.size() - kVertices * 3);
      s.grasped.resize(s.grasped.size() - 2);
      s.hands.resize(s.hands.size() - 6);
      s.motions.resize(s.motions.size() - 6);
      s.table.resize(s.table.size() - 2);
    }
    std::array<int, 2> none = {-1, -1};
    std::array<Eigen::Vector3d, 2> zero = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    for (int f = 0; f <= t.TotalFrames(); ++f) {
      Points p = mesh;
      for (int r = 0; r < kVertices; ++r) p(r, 2) += static_cast<float>(0.001 * rng.Uniform());
      if (f <= t.motion_frames) {
        std::array<Eigen::Vector3d, 2> mo = f < t.motion_frames ? t.motions[f] : zero;
        push_frame(p, t.grasp_vertex, t.positions[f], mo);
      } else {
        push_frame(p, none, zero, zero);
      }
    }
    frame += t.TotalFrames();
  }
  return s;
}

}  // namespace refold::testing
