#pragma once
// One camera frame as the estimators read it: the RGBD images and the camera that took them.
// The online cycle (correct/sensor.h) passes it by pointer without looking inside, so that
// OpenCV stays out of correct/; a robot fills it from its own camera.

#include "perception/camera.h"
#include "perception/rgbd_render.h"

namespace refold::estimate {

struct CameraFrame {
  perception::RgbdFrame rgbd;  ///< color (BGR) and depth; the estimators read only these two
  perception::Camera camera;   ///< intrinsics, pose and depth unit of the frame
};

}  // namespace refold::estimate
