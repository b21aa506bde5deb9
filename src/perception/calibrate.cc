#include "perception/calibrate.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/error.h"
#include "core/rng.h"

namespace refold::perception {

void CalibrationOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("CalibrationOptions." + m); };
  if (stride < 1 || stride > 64) fail("stride must be in [1, 64]");
  if (iterations < 1) fail("iterations must be >= 1");
  if (!(inlier_threshold > 0)) fail("inlier_threshold must be positive");
  if (!(max_range > 0)) fail("max_range must be positive");
}

namespace {

// least-squares plane through points (rows), normal towards the origin (camera)
bool FitLsq(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d* n, double* d) {
  if (pts.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  *n = es.eigenvectors().col(0).normalized();
  *d = -n->dot(mean);
  if (*d < 0) {
    *n = -*n;
    *d = -*d;
  }
  return true;
}

}  // namespace

PlaneFit FitTablePlane(const cv::Mat& depth, const Camera& camera,
                       const CalibrationOptions& options) {
  options.Validate();
  camera.Validate();
  if (depth.empty()) throw InputError("depth image is empty");
  if (depth.type() != CV_16UC1) throw InputError("depth image must be 16-bit single-channel");
  if (depth.cols != camera.width || depth.rows != camera.height) {
    throw InputError("depth image size " + std::to_string(depth.cols) + "x" +
                     std::to_string(depth.rows) + " differs from the camera's " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
  }
  const Eigen::Isometry3d c2w = camera.camera_to_world;
  std::vector<Eigen::Vector3d> pts;
  for (int y = 0; y < depth.rows; y += options.stride) {
    const uint16_t* row = depth.ptr<uint16_t>(y);
    for (int x = 0; x < depth.cols; x += options.stride) {
      if (!row[x]) continue;
      const double z = row[x] * camera.depth_unit;
      if (z > options.max_range) continue;
      Eigen::Vector3d c((x - camera.cx) / camera.fx * z, (y - camera.cy) / camera.fy * z, z);
      if (options.prior_radius > 0) {
        Eigen::Vector3d w = c2w * c;
        if (w.head<2>().norm() > options.prior_radius) continue;
      }
      pts.push_back(c);
    }
  }
  PlaneFit fit;
  fit.samples = static_cast<int>(pts.size());
  if (pts.size() < 100) {
    throw InputError("depth image: only " + std::to_string(pts.size()) +
                     " valid points near the workspace, too few to fit the table plane");
  }
  Rng rng(options.seed, 0xca1);
  int best = -1;
  Eigen::Vector3d bn = Eigen::Vector3d::UnitZ();
  double bd = 0;
  const size_t N = pts.size();
  for (int it = 0; it < options.iterations; ++it) {
    const Eigen::Vector3d& a = pts[rng.Below(N)];
    const Eigen::Vector3d& b = pts[rng.Below(N)];
    const Eigen::Vector3d& c = pts[rng.Below(N)];
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() < 1e-9) continue;
    n.normalize();
    double d = -n.dot(a);
    int count = 0;
    // score on a subsample for speed
    for (size_t k = it % 4; k < N; k += 4) {
      if (std::abs(n.dot(pts[k]) + d) < options.inlier_threshold) ++count;
    }
    if (count > best) {
      best = count;
      bn = n;
      bd = d;
    }
  }
  if (best < 3) throw ComputeError("table calibration: RANSAC found no plane");
  // least-squares refinement on the inliers, with a shrinking threshold
  double thr = options.inlier_threshold;
  std::vector<Eigen::Vector3d> in;
  for (int round = 0; round < 4; ++round) {
    in.clear();
    for (const auto& p : pts) {
      if (std::abs(bn.dot(p) + bd) < thr) in.push_back(p);
    }
    if (!FitLsq(in, &bn, &bd)) throw ComputeError("table calibration: too few plane inliers");
    double ss = 0;
    for (const auto& p : in) ss += std::pow(bn.dot(p) + bd, 2);
    const double rms = std::sqrt(ss / in.size());
    thr = std::max(0.002, std::min(thr, 3.0 * rms));
    fit.rms = rms;
  }
  if (bd < 0) {
    bn = -bn;
    bd = -bd;
  }
  fit.normal = bn;
  fit.d = bd;
  fit.inliers = static_cast<int>(in.size());
  return fit;
}

Camera CalibrateExtrinsics(const Camera& prior, const PlaneFit& plane) {
  const Eigen::Vector3d n = plane.normal.normalized();
  const Eigen::Isometry3d w2c = prior.camera_to_world.inverse();
  // prior world origin and x axis in the camera frame, projected onto the plane
  Eigen::Vector3d o = w2c * Eigen::Vector3d::Zero();
  o -= (n.dot(o) + plane.d) * n;
  Eigen::Vector3d x = w2c.linear() * Eigen::Vector3d::UnitX();
  x -= x.dot(n) * n;
  if (x.norm() < 1e-6) {
    x = w2c.linear() * Eigen::Vector3d::UnitY();
    x -= x.dot(n) * n;
  }
  x.normalize();
  Eigen::Vector3d y = n.cross(x);
  Eigen::Isometry3d world_to_cam = Eigen::Isometry3d::Identity();
  world_to_cam.linear().col(0) = x;
  world_to_cam.linear().col(1) = y;
  world_to_cam.linear().col(2) = n;
  world_to_cam.translation() = o;
  Camera out = prior;
  out.camera_to_world = world_to_cam.inverse();
  return out;
}

}  // namespace refold::perception
