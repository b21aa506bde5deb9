#include "estimate/rgbd_pipeline.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "estimate/camera_frame.h"

namespace refold::estimate {
namespace {

bool SameDepth(const CameraFrame& a, const CameraFrame& b) {
  return cv::countNonZero(a.rgbd.depth != b.rgbd.depth) == 0;
}

// Two cameras with the same seed give the same frames, frame after frame, and Reset starts the
// seeds again: the experiments repeat exactly.
TEST(SimulatedCamera, RepeatsItsNoiseFromTheSeed) {
  const Points cloth = FlatCloth();
  SimulatedCamera a(7), b(7);
  const auto a1 = a.Capture(cloth, {}), a2 = a.Capture(cloth, {}), b1 = b.Capture(cloth, {});
  b.Reset();
  const auto b2 = b.Capture(cloth, {});
  EXPECT_TRUE(SameDepth(*a1, *b1));
  EXPECT_TRUE(SameDepth(*a1, *b2));
  EXPECT_FALSE(SameDepth(*a1, *a2));  // the next frame's noise
}

// The perception half reads the frame's own camera: the flat cloth seen from a camera raised by
// 10 cm comes back where it lies (through the default camera it would float 10 cm low).
TEST(RgbdPipeline, PerceivesThroughTheFramesCamera) {
  const Points cloth = FlatCloth();
  CameraFrame frame;
  frame.camera = perception::DefaultCamera();
  frame.camera.camera_to_world.translation().z() += 0.10;
  perception::RgbdOptions exact;
  exact.noise = false;
  frame.rgbd = perception::RenderRgbd(cloth, {}, frame.camera, exact);
  RgbdPipeline p(nullptr);
  p.Reset(cloth);
  const Points seen = p.Perceive(frame, {});
  ASSERT_GT(seen.rows(), 1000);
  EXPECT_LT(seen.col(2).cwiseAbs().maxCoeff(), 0.005);  // on the table, z = 0
}

}  // namespace
}  // namespace refold::estimate
