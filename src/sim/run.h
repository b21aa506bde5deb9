#pragma once
// One whole manipulation: plan the arcs on the current cloth, grasp, follow, release, settle,
// and record the frames in a Sequence (frame convention of core/sequence.h).

#include <Eigen/Dense>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "core/sequence.h"
#include "manip/manipulation.h"
#include "sim/model.h"
#include "sim/state.h"

namespace refold::sim {

struct RunOptions {
  manip::ArcOptions arc;  ///< gripper speed, frame time and settle frames of the plan
  /// External interference (paper §VII-C, scenario 3): the table moves by `push` (m, XY) in
  /// total, evenly over the manipulation's frames [push_from, push_to), counted from the
  /// manipulation's first frame (0). push_to <= push_from means no push.
  Eigen::Vector2d push = Eigen::Vector2d::Zero();
  int push_from = 0;
  int push_to = 0;
  /// Gripper strain (sim/step.h, GripperStrain) above which the run is flagged
  /// `overstretched`: 5 %, a little above what woven cotton takes before it visibly yields and
  /// far above the < 1 % the cloth stretches under its own weight. The run still completes; the
  /// caller decides (the dataset generator redraws such manipulations).
  double max_strain = 0.05;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

struct RunResult {
  int motion_frames = 0;     ///< frames with gripper motion (release at this frame)
  double max_strain = 0;     ///< largest GripperStrain over the motion frames
  double wall_s = 0;         ///< wall-clock seconds of the run
  bool overstretched = false;  ///< max_strain > RunOptions::max_strain
  std::string message;       ///< one line for humans
};

/// Runs manipulation `m` from `state` (which it advances to the settled end state) and appends
/// its frames to `seq` (when not null): if `seq` is empty it first records `state` as frame 0;
/// the manipulation then starts at the sequence's last frame (taking over its grasp state) and
/// adds motion_frames + settle_frames frames. The table moves per `options` (push).
/// Throws ComputeError on divergence (frames up to the failure are not appended), InputError
/// for a manipulation that cannot be planned, std::invalid_argument for bad options.
RunResult RunManipulation(const Model& model, const manip::Manipulation& m,
                          const RunOptions& options, State* state, Sequence* seq);

/// Steps `state` through given per-frame hand motions (one row per frame, m, world), for
/// motions not planned by RunManipulation (corrected trajectories, probes): both hands let go
/// before row `release` and, if still holding, after the last row; `table_motion(k)`, when
/// given, is the table's XY motion over row k. Throws ComputeError on divergence.
void RunMotions(const Model& model, State* state,
                const std::vector<std::array<Eigen::Vector3d, 2>>& motions, int release,
                const std::function<Eigen::Vector2d(int)>& table_motion = nullptr);

}  // namespace refold::sim
