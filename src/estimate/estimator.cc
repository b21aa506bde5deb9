#include "estimate/estimator.h"

#include "core/clock.h"
#include "core/error.h"
#include "nn/threading.h"

namespace refold::estimate {

void EstimatorOptions::Validate() const {
  tracker.Validate();
  segment.Validate();
  back_project.Validate();
}

Points Estimate::MuWorld() const { return track.frame.ToWorld(track.estimate.mu); }

Points Estimate::SigmaWorld() const {
  return track.estimate.sigma / static_cast<float>(kNormScale * kNormScale);
}

Estimator::Estimator(VtmModel model, const EstimatorOptions& options)
    : model_(std::move(model)), options_((options.Validate(), options)), tracker_(options.tracker) {}

Estimator Estimator::Load(const std::string& model_dir, const EstimatorOptions& options) {
  nn::ApplyThreadingPolicy();
  return Estimator(VtmModel::Load(model_dir), options);
}

void Estimator::Reset(const std::optional<Points>& reference) {
  tracker_.Reset(reference);
  mask_ = cv::Mat();
}

GaussianMesh FromCanonical(const GaussianMesh& canonical,
                           const perception::CanonicalHeading& heading) {
  if (heading.IsIdentity()) return canonical;
  return {heading.Undo(canonical.mu), heading.UndoVariances(canonical.sigma)};
}

perception::VtmHints HintsInGrid(const NormFrame& frame,
                                 const perception::CanonicalHeading& heading,
                                 const std::vector<GripperHint>& held) {
  Points probes = Points::Zero(3, 3);  // the table origin, then the grippers
  std::array<std::pair<int, Eigen::Vector3f>, 2> hands = {{{-1, {}}, {-1, {}}}};
  for (size_t h = 0; h < 2 && h < held.size(); ++h) {
    hands[h].first = held[h].vertex;
    probes.row(1 + h) = held[h].position.cast<float>().transpose();
  }
  probes = heading.Apply(frame.ToNormalized(probes));
  for (int h = 0; h < 2; ++h) hands[h].second = probes.row(1 + h).transpose();
  return perception::MakeVtmHints(probes.row(0).head<2>().transpose(), hands);
}

Estimate Estimator::FromVoxels(const VoxelGrid& voxels, const NormFrame& frame,
                               const std::vector<GripperHint>& grippers,
                               const perception::CanonicalHeading& heading,
                               const perception::VtmHints* hints) {
  if (voxels.data.size() != static_cast<size_t>(kVtmInputs))
    throw InputError("voxel grid: expected 32x32x32 voxels");
  Estimate e;
  e.occupied_voxels = voxels.Occupied();
  if (e.occupied_voxels == 0) throw InputError("voxel grid: no occupied voxel (nothing to estimate)");
  Stopwatch t0;
  perception::VtmHints own{};
  if (model_.config().hint_inputs && hints == nullptr) {
    own = HintsInGrid(frame, heading, grippers);
    hints = &own;
  }
  e.net = FromCanonical(model_.Predict(voxels, hints), heading);
  e.estimation_ms = t0.Milliseconds();
  t0 = Stopwatch();
  e.track = tracker_.Update(e.net, frame, grippers);
  e.refinement_ms = t0.Milliseconds();
  e.mesh = e.track.mesh_world;
  return e;
}

Estimate Estimator::FromPoints(const Points& world_points, const std::vector<GripperHint>& grippers) {
  if (world_points.rows() == 0) throw InputError("point cloud: no points");
  Stopwatch t0;
  // InputError on NaN / infinity
  perception::VoxelInput in =
      perception::MakeVoxelInput(world_points, model_.config().canonical_heading);
  const double voxel_ms = t0.Milliseconds();
  if (in.grid.Occupied() == 0) {
    throw InputError("point cloud: none of its " + std::to_string(world_points.rows()) +
                     " points lies in the voxel workspace (above the table, within 0.17 m of "
                     "its centre)");
  }
  Estimate e = FromVoxels(in.grid, in.frame, grippers, in.heading);
  e.estimation_ms += voxel_ms;
  e.input_points = static_cast<int>(world_points.rows());
  e.dropped_points = in.grid.dropped;
  return e;
}

Estimate Estimator::FromRgbd(const cv::Mat& color, const cv::Mat& depth,
                             const perception::Camera& camera,
                             const std::vector<GripperHint>& grippers,
                             const std::vector<Eigen::Vector3d>& gripper_positions) {
  perception::CheckRgbd(color, depth, camera);
  Stopwatch t0;
  cv::Mat mask =
      perception::SegmentCloth(color, depth, camera, options_.segment, mask_, gripper_positions);
  Points points =
      perception::BackProjectMask(depth, mask, camera, options_.back_project, gripper_positions);
  const double seg_ms = t0.Milliseconds();
  if (points.rows() == 0) throw InputError("RGBD frame: no cloth found (empty segmentation)");
  mask_ = mask;
  Estimate e = FromPoints(points, grippers);
  e.estimation_ms += seg_ms;
  return e;
}

}  // namespace refold::estimate
