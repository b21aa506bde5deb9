#pragma once
// The simulated camera (the sensor of correct/sensor.h) and the perception half of the `rgbd`
// and `rgbd-model` estimate paths (correct/rgbd_estimator.h, correct/tracking_estimator.h): a
// noisy synthetic RGBD frame of a mesh; its segmentation, back-projection and, for `rgbd`, the
// VtM net and the tracker. Its interface names no perception or OpenCV type (the camera frame
// is passed by pointer), so the online cycle in correct/ builds without OpenCV.

#include <Eigen/Dense>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "core/grid.h"
#include "estimate/vtm.h"

namespace refold::estimate {

/// A camera frame (estimate/camera_frame.h, which brings OpenCV); passed here by pointer only.
struct CameraFrame;

/// The simulated sensor: a noisy synthetic RGBD frame of a mesh from the default camera, the
/// noise seeded per frame (seed + 7919 × the frames captured since Reset).
class SimulatedCamera {
 public:
  explicit SimulatedCamera(uint64_t seed);
  ~SimulatedCamera();
  /// A new manipulation: the noise seeds start again.
  void Reset();
  /// The frame of `cloth` (world mesh) held at `grippers` (world).
  std::shared_ptr<const CameraFrame> Capture(const Points& cloth,
                                             const std::vector<Eigen::Vector3d>& grippers);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The perception half of the `rgbd` and `rgbd-model` estimate paths, and the VtM net and the
/// tracker of `rgbd`.
class RgbdPipeline {
 public:
  /// `vtm` may be null when only Perceive and SyntheticView are used.
  explicit RgbdPipeline(const VtmModel* vtm);
  ~RgbdPipeline();
  /// A new manipulation: the tracker's labeling is aligned to `start_mesh` (world).
  void Reset(const Points& start_mesh);
  /// Segments `frame` (tracking the previous mask), back-projects, voxelizes, runs the VtM net
  /// and the tracker with the grippers holding `held` (vertex, world position). Returns the
  /// refined mesh (world, tracker labeling). ComputeError when no cloth is in view and there is
  /// no previous result.
  Points Estimate(const CameraFrame& frame,
                  const std::vector<std::pair<int, Eigen::Vector3d>>& held);

  /// The perception half of Estimate: the world points (m) of the cloth in `frame` with the
  /// grippers at `grippers`, segmented (tracking the previous mask) and back-projected. Empty
  /// when no cloth is in view.
  Points Perceive(const CameraFrame& frame, const std::vector<Eigen::Vector3d>& grippers);
  /// What the camera of the last perceived frame (the default camera before any) would see of
  /// `mesh` held at `grippers`: its noise-free depth on its true silhouette, back-projected like
  /// Perceive's (the model side of estimate/point_fit.h).
  Points SyntheticView(const Points& mesh, const std::vector<Eigen::Vector3d>& grippers) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace refold::estimate
