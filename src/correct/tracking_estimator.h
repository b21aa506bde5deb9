#pragma once
// The `rgbd-model` estimate path (our addition; docs/correction.md, "Tracking with the robot's
// model"). The paper's rgbd path asks the VtM net for the whole shape at every check; ours is
// too inaccurate for that (docs/results/estimation.md: 0.13 cloth lengths), and corrections
// made on its estimates are worse than none. This estimator instead keeps a twin of the cloth
// on the robot's own simulator (nominal material and friction, the table still): at each check
// the twin replays the motions executed since the previous check from the previous estimate,
// and estimate/point_fit.h moves the result onto the points of the check's RGBD frame
// (segmented and back-projected: the same perception as the rgbd path). So the
// model carries what the camera cannot see (the underside, the base under the flap) and the
// camera corrects what the model got wrong (a pushed table, a slip). The held vertices are the
// twin's, which starts from the known start mesh: labels stay the simulator's and the goal's.

#include <optional>

#include "correct/controller.h"
#include "estimate/point_fit.h"
#include "estimate/rgbd_pipeline.h"
#include "sim/model.h"
#include "sim/state.h"

namespace refold::correct {

class ModelTrackingEstimator : public Estimator {
 public:
  /// `model`: the robot's simulator.
  explicit ModelTrackingEstimator(sim::Model model, const estimate::PointFitOptions& fit = {});
  void Begin(const Points& start_mesh) override;
  void Executed(const HandMotions& executed) override { executed_ = executed; }
  /// `seen` must hold a camera frame (std::invalid_argument otherwise).
  ShapeEstimate Estimate(const Observation& seen) override;

 private:
  sim::Model model_;
  estimate::RgbdPipeline pipeline_;
  estimate::PointFitOptions fit_;
  Points start_;
  std::optional<sim::State> twin_;  ///< at the last estimate, with the twin's velocities
  HandMotions executed_;
  size_t stepped_ = 0;         ///< executed rows the twin has replayed
};

}  // namespace refold::correct
