#pragma once
// One simulated sequence in memory: the per-frame arrays of the on-disk layout
// (docs/data-format.md). HDF5 I/O lives in data/; the simulator fills this struct.
//
// Frame indexing: frame 0 is the initial state. Manipulation k spans frames [first, last]
// (inclusive) with last = first + motion_frames + 40; manipulation k+1 starts at frame `last`
// of k (a shared frame, whose grasp state belongs to k+1). Within manipulation k, hands[f] and
// grasped[f] describe the grippers for f in [first, first + motion_frames] (the hand reaches its
// release point at first + motion_frames and lets go there); motions[f] = hands[f+1] - hands[f]
// for f in [first, first + motion_frames) and zero otherwise (release frame, settle frames,
// a hand that holds nothing). hands is NaN where a hand holds nothing.

#include <array>
#include <cstdint>
#include <vector>

#include "core/grid.h"

namespace refold {

struct Sequence {
  std::vector<float> positions;     ///< [F][1024][3] world frame, meters
  std::vector<int16_t> grasped;     ///< [F][2] vertex held by hand 0 / hand 1, -1 if none
  std::vector<float> hands;         ///< [F][2][3] gripper positions (NaN when not holding)
  std::vector<float> motions;       ///< [F][2][3] per-frame hand motions, meters
  std::vector<float> table;         ///< [F][2] table XY offset from its initial pose, meters
  std::vector<std::array<float, 6>> manipulations;  ///< [K][6] (NaN NaN for no second grasp)
  std::vector<std::array<int32_t, 2>> spans;        ///< [K][2] first and last frame, inclusive

  int frames() const { return static_cast<int>(grasped.size() / 2); }
  int manipulation_count() const { return static_cast<int>(spans.size()); }

  /// Positions of frame f as a 1024 x 3 mesh (copy).
  Points Frame(int f) const {
    Points p(kVertices, 3);
    std::copy_n(positions.data() + static_cast<size_t>(f) * kVertices * 3, kVertices * 3, p.data());
    return p;
  }
};

/// Appends `run`, recorded from its own frame 0, to `seq`. When `seq` has frames, run's frame 0
/// is seq's last frame (the shared frame): its positions and table stay, its grasp record and
/// motions become run's; run's manipulations and spans follow, shifted to seq's frames.
void AppendSequence(Sequence&& run, Sequence* seq);

}  // namespace refold
