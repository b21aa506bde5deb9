#include "estimate/rgbd_pipeline.h"

#include <opencv2/core.hpp>
#include <stdexcept>

#include "core/error.h"
#include "estimate/camera_frame.h"
#include "estimate/estimator.h"
#include "estimate/tracker.h"
#include "perception/segment.h"
#include "perception/voxel_input.h"

namespace refold::estimate {

struct SimulatedCamera::Impl {
  uint64_t seed;
  uint64_t frames = 0;  // since Reset
  perception::Camera camera = perception::DefaultCamera();
  perception::RgbdOptions rgbd;
};

SimulatedCamera::SimulatedCamera(uint64_t seed) : impl_(std::make_unique<Impl>()) {
  impl_->seed = seed;
}

SimulatedCamera::~SimulatedCamera() = default;

void SimulatedCamera::Reset() { impl_->frames = 0; }

std::shared_ptr<const CameraFrame> SimulatedCamera::Capture(
    const Points& cloth, const std::vector<Eigen::Vector3d>& grippers) {
  Impl& s = *impl_;
  perception::RgbdOptions ro = s.rgbd;
  ro.seed = s.seed + 7919 * s.frames++;
  auto frame = std::make_shared<CameraFrame>();
  frame->rgbd = perception::RenderRgbd(cloth, grippers, s.camera, ro);
  frame->camera = s.camera;
  return frame;
}

struct RgbdPipeline::Impl {
  const VtmModel* vtm;
  perception::Camera camera = perception::DefaultCamera();  // the last perceived frame's
  perception::RgbdOptions synthetic;  // SyntheticView's render: exact depth, the cloth only
  perception::SegmentOptions segment;
  perception::BackProjectOptions back_project;
  Tracker tracker;
  cv::Mat previous_mask;
};

RgbdPipeline::RgbdPipeline(const VtmModel* vtm) : impl_(std::make_unique<Impl>()) {
  impl_->vtm = vtm;
  impl_->synthetic.noise = false;
  impl_->synthetic.cloth_only = true;  // only the cloth's pixels are back-projected
}

RgbdPipeline::~RgbdPipeline() = default;

void RgbdPipeline::Reset(const Points& start_mesh) {
  impl_->tracker.Reset(start_mesh);
  impl_->previous_mask = cv::Mat();
}

Points RgbdPipeline::Perceive(const CameraFrame& frame,
                              const std::vector<Eigen::Vector3d>& grippers) {
  Impl& s = *impl_;
  s.camera = frame.camera;
  cv::Mat mask = perception::SegmentCloth(frame.rgbd.color, frame.rgbd.depth, s.camera, s.segment,
                                          s.previous_mask, grippers);
  s.previous_mask = mask;
  return perception::BackProjectMask(frame.rgbd.depth, mask, s.camera, s.back_project, grippers);
}

Points RgbdPipeline::SyntheticView(const Points& mesh,
                                   const std::vector<Eigen::Vector3d>& grippers) const {
  const Impl& s = *impl_;
  perception::RgbdFrame frame = perception::RenderRgbd(mesh, grippers, s.camera, s.synthetic);
  return perception::BackProjectMask(frame.depth, frame.cloth_mask, s.camera, s.back_project,
                                     grippers);
}

Points RgbdPipeline::Estimate(const CameraFrame& frame,
                              const std::vector<std::pair<int, Eigen::Vector3d>>& held) {
  Impl& s = *impl_;
  if (s.vtm == nullptr) throw std::invalid_argument("RgbdPipeline::Estimate: no VtM model");
  std::vector<Eigen::Vector3d> grippers;
  std::vector<GripperHint> hints;
  for (const auto& [v, p] : held) {
    grippers.push_back(p);
    hints.push_back({v, p});
  }
  Points points = Perceive(frame, grippers);
  if (points.rows() < 20) {
    if (!s.tracker.previous()) throw ComputeError("rgbd estimate: no cloth points in view");
    return *s.tracker.previous();
  }
  perception::VoxelInput in = perception::MakeVoxelInput(points, s.vtm->config().canonical_heading);
  const perception::VtmHints h = HintsInGrid(in.frame, in.heading, hints);
  GaussianMesh g = FromCanonical(s.vtm->Predict(in.grid, &h), in.heading);
  return s.tracker.Update(g, in.frame, hints).mesh_world;
}

}  // namespace refold::estimate
