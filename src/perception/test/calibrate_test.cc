#include "perception/calibrate.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include "core/error.h"
#include "perception/rgbd_render.h"
#include "perception/test/test_scenes.h"

namespace refold::perception {
namespace {

// The true camera differs from the nominal one by a tilt and an offset; calibrating with the
// nominal camera as the prior must recover the true table plane.
TEST(Calibrate, RecoversTiltedOffsetTablePlane) {
  Camera nominal = DefaultCamera();
  Camera truth = nominal;
  Eigen::Isometry3d perturb = Eigen::Isometry3d::Identity();
  perturb.linear() = (Eigen::AngleAxisd(4.0 * M_PI / 180, Eigen::Vector3d(1, 0.3, 0).normalized()))
                         .toRotationMatrix();
  perturb.translation() = Eigen::Vector3d(0.03, -0.02, 0.045);
  truth.camera_to_world = perturb * nominal.camera_to_world;
  RgbdOptions ro;
  ro.seed = 5;
  RgbdFrame f = RenderRgbd(testing::FlatScene().mesh, {}, truth, ro);
  PlaneFit fit = FitTablePlane(f.depth, nominal);
  Camera cal = CalibrateExtrinsics(nominal, fit);
  // true table plane in the camera frame: normal = R^T z, distance = camera height
  const Eigen::Vector3d n_true = truth.camera_to_world.linear().transpose() * Eigen::Vector3d::UnitZ();
  const double d_true = truth.camera_to_world.translation().z();
  const Eigen::Vector3d n_cal = cal.camera_to_world.linear().transpose() * Eigen::Vector3d::UnitZ();
  const double d_cal = cal.camera_to_world.translation().z();
  const double angle = std::acos(std::min(1.0, n_true.dot(n_cal))) * 180 / M_PI;
  EXPECT_LT(angle, 0.5);
  EXPECT_LT(std::abs(d_true - d_cal), 0.001);
  EXPECT_GT(std::acos(std::min(1.0, n_true.dot(nominal.camera_to_world.linear().transpose() *
                                                 Eigen::Vector3d::UnitZ()))) * 180 / M_PI,
            3.0);  // the prior really was off
  // table points of the true scene land at z = 0 in the calibrated frame
  const Eigen::Vector3d p_true(0.2, 0.25, 0.0);
  Eigen::Vector3d cam_pt = truth.WorldToCamera(p_true);
  EXPECT_LT(std::abs((cal.camera_to_world * cam_pt).z()), 0.001);
  EXPECT_GT(fit.inliers, 1000);
  EXPECT_LT(fit.rms, 0.004);
}

TEST(Calibrate, RejectsBadDepth) {
  Camera c = DefaultCamera();
  cv::Mat eight(576, 640, CV_8UC1, cv::Scalar(1));
  EXPECT_THROWS_MESSAGE(FitTablePlane(eight, c), InputError,
                        "depth image must be 16-bit single-channel");
  cv::Mat empty(576, 640, CV_16UC1, cv::Scalar(0));
  EXPECT_THROWS_MESSAGE(FitTablePlane(empty, c), InputError, "too few to fit the table plane");
  cv::Mat small(100, 100, CV_16UC1, cv::Scalar(800));
  EXPECT_THROWS_MESSAGE(FitTablePlane(small, c), InputError,
                        "depth image size 100x100 differs from the camera's 640x576");
}

}  // namespace
}  // namespace refold::perception
