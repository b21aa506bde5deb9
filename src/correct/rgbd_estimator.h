#pragma once
// The `rgbd` estimate path (paper §VII-G): the simulated scene rendered as a synthetic RGBD frame
// (cloth + grippers and forearms, sensor noise), GrabCut + contour segmentation (tracking the
// previous mask), back-projection to world points, the VtM net's voxel input, the VtM net and
// refinement with the online tracker (warm start, symmetry alignment to the known start mesh and
// to the grippers). A hand's grasp flag goes to the estimate's vertex nearest to its gripper
// (DESIGN.md).

#include <memory>

#include "correct/controller.h"
#include "estimate/rgbd_pipeline.h"

namespace refold::correct {

class RgbdEstimator : public Estimator {
 public:
  /// `seed`: sensor noise of the first frame (advanced per frame).
  RgbdEstimator(const estimate::VtmModel* vtm, uint64_t seed = 0);
  void Begin(const Points& start_mesh) override;
  ShapeEstimate Estimate(const Model& model, const State& state) override;

 private:
  estimate::RgbdPipeline pipeline_;
};

}  // namespace refold::correct
