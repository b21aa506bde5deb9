#pragma once
// The Table III protocol (paper §VII-E): per example (manipulation) a start frame i drawn
// uniformly from [0, n_example - horizon], prediction of frame i + horizon from s_i and
// m_{i:i+horizon-1}; when the example is shorter than the horizon, the whole example from
// frame 0. Error: mean vertex distance in cloth-side units (normalized distance / 1.4); labels
// kept (no symmetry minimum). Time: wall time of one batch-1 prediction of the final shape.

#include <string>
#include <vector>

#include "predict/examples.h"
#include "predict/predictor.h"

namespace refold::predict {

struct HorizonStats {
  int horizon = 0;
  int count = 0;
  double mean = 0, stddev = 0, median = 0;  ///< cloth-side units
  /// The "nothing moves" baseline on the same starts: s_i taken as the prediction of
  /// s_{i+horizon}; what a net must beat to have learned anything about the hands.
  double still_mean = 0;
  /// The "kinematic" baseline on the same starts: each held vertex moved by its hand's summed
  /// motions over the window, every other vertex where it was at s_i.
  double kinematic_mean = 0;
  double time_ms = 0;                       ///< mean time per prediction
  double time_median_ms = 0;
};

/// One horizon over `examples`; starts drawn from Rng(seed, horizon). With `rotate_angle`
/// non-zero, inputs are turned about z by it and the prediction turned back before comparing
/// (the equivariance check).
HorizonStats EvaluateHorizon(const Predictor& predictor,
                             const std::vector<ManipulationExample>& examples, int horizon,
                             uint64_t seed, double rotate_angle = 0.0);

/// The kinematic baseline's shape [1024, 3] for the window of `horizon` motions from frame i.
torch::Tensor KinematicPrediction(const ManipulationExample& example, int64_t i, int64_t horizon);

/// Error of every frame along one example (frames 1..n from s_0): cloth-side units, and the
/// predicted normalized shapes [n, 1024, 3].
std::vector<double> ErrorAlong(const Predictor& predictor, const ManipulationExample& example,
                               torch::Tensor* predicted = nullptr);

}  // namespace refold::predict
