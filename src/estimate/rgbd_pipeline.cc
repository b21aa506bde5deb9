#include "estimate/rgbd_pipeline.h"

#include <opencv2/core.hpp>
#include <stdexcept>

#include "core/clock.h"
#include "core/error.h"
#include "estimate/estimator.h"
#include "estimate/tracker.h"
#include "perception/camera.h"
#include "perception/rgbd_render.h"
#include "perception/segment.h"
#include "perception/voxel_input.h"

namespace refold::estimate {

struct RgbdPipeline::Impl {
  const VtmModel* vtm;
  uint64_t seed;
  Camera camera = DefaultCamera();
  RgbdOptions rgbd;
  SegmentOptions segment;
  BackProjectOptions back_project;
  Tracker tracker;
  cv::Mat previous_mask;
  uint64_t frames = 0;
  double render_s = 0;  // the last noisy frame's
};

RgbdPipeline::RgbdPipeline(const VtmModel* vtm, uint64_t seed)
    : impl_(std::make_unique<Impl>()) {
  impl_->vtm = vtm;
  impl_->seed = seed;
}

RgbdPipeline::~RgbdPipeline() = default;

void RgbdPipeline::Reset(const Points& start_mesh) {
  impl_->tracker.Reset(start_mesh);
  impl_->previous_mask = cv::Mat();
  impl_->frames = 0;
}

Points RgbdPipeline::Observe(const Points& cloth, const std::vector<Eigen::Vector3d>& grippers) {
  Impl& s = *impl_;
  RgbdOptions ro = s.rgbd;
  ro.seed = s.seed + 7919 * s.frames++;
  const Stopwatch render;
  RgbdFrame frame = RenderRgbd(cloth, grippers, s.camera, ro);
  s.render_s = render.Seconds();
  cv::Mat mask = SegmentCloth(frame.color, frame.depth, s.camera, s.segment, s.previous_mask,
                              grippers);
  s.previous_mask = mask;
  return BackProjectMask(frame.depth, mask, s.camera, s.back_project, grippers);
}

double RgbdPipeline::last_render_s() const { return impl_->render_s; }

Points RgbdPipeline::SyntheticView(const Points& mesh,
                                   const std::vector<Eigen::Vector3d>& grippers) const {
  const Impl& s = *impl_;
  RgbdOptions ro = s.rgbd;
  ro.noise = false;
  ro.cloth_only = true;  // only the cloth's pixels are back-projected
  RgbdFrame frame = RenderRgbd(mesh, grippers, s.camera, ro);
  return BackProjectMask(frame.depth, frame.cloth_mask, s.camera, s.back_project, grippers);
}

Points RgbdPipeline::Estimate(const Points& cloth,
                              const std::vector<std::pair<int, Eigen::Vector3d>>& held) {
  Impl& s = *impl_;
  if (s.vtm == nullptr) throw std::invalid_argument("RgbdPipeline::Estimate: no VtM model");
  std::vector<Eigen::Vector3d> grippers;
  std::vector<GripperHint> hints;
  for (const auto& [v, p] : held) {
    grippers.push_back(p);
    hints.push_back({v, p});
  }
  Points points = Observe(cloth, grippers);
  if (points.rows() < 20) {
    if (!s.tracker.previous()) throw ComputeError("rgbd estimate: no cloth points in view");
    return *s.tracker.previous();
  }
  VoxelInput in = MakeVoxelInput(points, s.vtm->config().canonical_heading);
  GaussianMesh g = FromCanonical(s.vtm->Predict(in.grid), in.heading);
  return s.tracker.Update(g, in.frame, hints).mesh_world;
}

}  // namespace refold::estimate
