#pragma once
// The seam sweep (docs/estimation.md): one cloth shape turned about its centroid through a
// quarter turn, each turn estimated on its own from the evaluation's synthetic view (the
// nominal camera, no augmentation). A net that has learned the 8 labelings scores alike at
// every turn; one with a labeling seam fails, or shrinks its answer, at some turns.

#include <vector>

#include "core/grid.h"
#include "estimate/estimator.h"
#include "perception/training_input.h"

namespace refold::estimate {

struct HeadingSweepPoint {
  double turn_deg = 0;
  double mu_error = 0;    ///< mean vertex error of mu, cloth lengths (min over labelings)
  double mu_radius = 0;   ///< RMS XY distance of mu's vertices from their centroid, cloth lengths
  double truth_radius = 0;  ///< the same of the turned truth
};

/// The evaluation's synthetic view of a frame for `estimator`'s model (Tables I-II and the
/// sweep): the nominal camera, occlusion and noise, no augmentation, the model's heading frame.
perception::TrainingInputOptions EvaluationInputOptions(const Estimator& estimator);

/// Turns `mesh` (world meters) by 0, step, ... < 90 degrees about its centroid and estimates
/// each from its synthetic view with `estimator` (reset before each; mu, no refinement).
std::vector<HeadingSweepPoint> HeadingSweep(Estimator& estimator, const Points& mesh,
                                            double step_deg = 5);

/// The largest mu error of a sweep over its median.
double WorstOverMedian(const std::vector<HeadingSweepPoint>& sweep);

}  // namespace refold::estimate
