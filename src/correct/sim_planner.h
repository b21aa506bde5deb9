#pragma once
// A physics-model planner (our addition; a baseline for the learned predictor, docs/correction.md).
// It predicts by simulating the remaining motions from the estimated shape on the robot's own
// simulator: nominal material and friction, no disturbance, because the robot does not know
// what the world will do. It corrects with damped Gauss-Newton on the release-point shift (x, y
// per held hand), whose Jacobian comes from forward differences, one rollout per parameter.
//
// It answers the question the learned predictor cannot: with a model whose predictions are
// good but not exact (it misses the slip and the push it is correcting), does the online cycle
// of paper §III-A beat no correction?

#include "correct/controller.h"
#include "sim/model.h"

namespace refold::correct {

class SimPlanner : public Planner {
 public:
  /// `model`: the robot's simulator. `options`: loss_threshold, max_iterations (Gauss-Newton
  /// steps, at most 3 are used), max_release_shift and max_total_release_shift (normalized
  /// units, as for NetPlanner). `settle_frames`: the zero rows at the end of every `motions`.
  SimPlanner(Model model, const OptimizerOptions& options, int settle_frames);
  void Begin(const Points& first_frame_mesh, const Points& goal) override;
  Points PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) override;
  CorrectionSummary Correct(const ShapeEstimate& now, const Points& goal, int free_frames,
                            HandMotions* motions) override;

  /// Forward-difference step of the Jacobian, m.
  static constexpr double kStep = 0.005;

 private:
  Model model_;
  OptimizerOptions options_;
  int settle_frames_;
  /// Release shift (m, xy per hand) of this manipulation's corrections so far.
  std::array<Eigen::Vector2d, 2> release_shift_ = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
};

}  // namespace refold::correct
