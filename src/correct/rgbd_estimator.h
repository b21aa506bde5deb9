#pragma once
// The `rgbd` estimate path (paper §VII-G): the camera frame of an RgbdSensor (or a robot's),
// GrabCut + contour segmentation (tracking the previous mask), back-projection to world points,
// the VtM net's voxel input, the VtM net and refinement with the online tracker (warm start,
// symmetry alignment to the known start mesh and to the grippers). A hand's grasp flag goes to
// the estimate's vertex nearest to its gripper (DESIGN.md).

#include "correct/controller.h"
#include "estimate/rgbd_pipeline.h"

namespace refold::correct {

class RgbdEstimator : public Estimator {
 public:
  explicit RgbdEstimator(const estimate::VtmModel* vtm);
  void Begin(const Points& start_mesh) override;
  /// `seen` must hold a camera frame (std::invalid_argument otherwise).
  ShapeEstimate Estimate(const Observation& seen) override;

 private:
  estimate::RgbdPipeline pipeline_;
};

}  // namespace refold::correct
