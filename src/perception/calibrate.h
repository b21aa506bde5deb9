#pragma once
// Table calibration (docs/perception.md): a RANSAC plane fit to the depth points around the
// workspace, refined by least squares on its inliers, then extrinsics that put the table at
// z = 0. The plane fixes tilt and height; the remaining freedom (the world origin on the table and
// the direction of +x) is taken from the prior extrinsics: the prior world origin and x axis
// projected onto the fitted plane.

#include <Eigen/Dense>
#include <cstdint>
#include <opencv2/core.hpp>

#include "perception/camera.h"

namespace refold::perception {

struct CalibrationOptions {
  int stride = 3;                    ///< use every stride-th pixel in x and y
  int iterations = 400;              ///< RANSAC hypotheses
  double inlier_threshold = 0.008;   ///< RANSAC inlier distance, meters
  double max_range = 2.5;            ///< ignore depth beyond this, meters
  /// Only points whose prior-world XY lies within this radius of the prior world origin are
  /// used ("around the cloth"); <= 0 uses the whole image.
  double prior_radius = 0.5;
  uint64_t seed = 0;                 ///< RANSAC sampling seed
  void Validate() const;
};

/// A plane n . p + d = 0 in the camera frame, n pointing towards the camera (d > 0).
struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0;
  int samples = 0;   ///< points considered
  int inliers = 0;   ///< points within the final threshold
  double rms = 0;    ///< inlier rms distance, meters
};

/// Throws InputError when the depth image is not 16-bit single-channel, differs from the camera
/// size, or has too few valid points; ComputeError when no plane is found.
PlaneFit FitTablePlane(const cv::Mat& depth, const Camera& camera,
                       const CalibrationOptions& options = {});

/// `prior` with extrinsics that put the fitted plane at z = 0 (see the file comment).
Camera CalibrateExtrinsics(const Camera& prior, const PlaneFit& plane);

}  // namespace refold::perception
