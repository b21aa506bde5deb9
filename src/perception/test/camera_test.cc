#include "perception/camera.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <cstdio>
#include <fstream>
#include <string>

#include "core/error.h"

namespace refold::perception {
namespace {

std::string TempFile(const std::string& name) {
  return ::testing::TempDir() + "/" + name;
}

TEST(Camera, DefaultLooksAtOriginFromOppositeTheRobot) {
  Camera c = DefaultCamera();
  EXPECT_LT(c.Centre().x(), 0.0);  // the robot is on +x
  EXPECT_NEAR(c.Centre().z(), 0.6, 1e-12);
  Eigen::Vector3d p = c.Project(Eigen::Vector3d::Zero());
  EXPECT_NEAR(p.x(), c.cx, 1e-9);
  EXPECT_NEAR(p.y(), c.cy, 1e-9);
  EXPECT_NEAR(p.z(), std::sqrt(0.72), 1e-9);
  // a point nearer the camera appears lower in the image
  EXPECT_GT(c.Project(Eigen::Vector3d(-0.1, 0, 0)).y(), c.cy);
  // +y appears on the left (the camera looks towards +x)
  EXPECT_LT(c.Project(Eigen::Vector3d(0, 0.1, 0)).x(), c.cx);
}

TEST(Camera, ProjectInvertsBackProject) {
  Camera c = DefaultCamera();
  Eigen::Vector3d w(0.05, -0.07, 0.02);
  Eigen::Vector3d p = c.Project(w);
  EXPECT_LT((c.BackProject(p.x(), p.y(), p.z()) - w).norm(), 1e-12);
}

TEST(Camera, JsonRoundTrip) {
  Camera c = DefaultCamera();
  c.fx = 420.5;
  const std::string path = TempFile("cam_roundtrip.json");
  WriteCameraJson(path, c);
  Camera r = ReadCameraJson(path);
  EXPECT_EQ(r.width, 640);
  EXPECT_EQ(r.height, 576);
  EXPECT_DOUBLE_EQ(r.fx, 420.5);
  EXPECT_LT((r.camera_to_world.matrix() - c.camera_to_world.matrix()).norm(), 1e-12);
}

TEST(Camera, MissingFieldNamesFileAndField) {
  const std::string path = TempFile("cam_missing.json");
  {
    std::ofstream f(path);
    f << R"({"width": 640, "height": 576, "fx": 417, "cx": 319.5, "cy": 287.5,
            "camera_to_world": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})";
  }
  try {
    ReadCameraJson(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'fy'"), std::string::npos) << e.what();
  }
}

TEST(Camera, BadRotationIsRejected) {
  const std::string path = TempFile("cam_badrot.json");
  {
    std::ofstream f(path);
    f << R"({"width": 640, "height": 576, "fx": 417, "fy": 452, "cx": 319.5, "cy": 287.5,
            "camera_to_world": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})";
  }
  EXPECT_THROWS_MESSAGE(ReadCameraJson(path), InputError,
                        "camera_to_world rotation must be orthonormal and right-handed");
}

// The message ReadCameraJson gives for a camera file of `json`, or "" when it reads it.
std::string CameraErrorOf(const std::string& json) {
  const std::string path = TempFile("cam_bounds.json");
  std::ofstream(path) << json;
  try {
    ReadCameraJson(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Camera, AbsurdIntrinsicsAndABadBottomRowAreRejected) {
  auto camera = [](const std::string& fx, const std::string& bottom) {
    return R"({"width": 640, "height": 576, "fx": )" + fx +
           R"(, "fy": 452, "cx": 319.5, "cy": 287.5,
              "camera_to_world": [[1,0,0,0],[0,1,0,0],[0,0,1,0],)" + bottom + "]}";
  };
  EXPECT_EQ(CameraErrorOf(camera("417", "[0,0,0,1]")), "");
  EXPECT_NE(CameraErrorOf(camera("1e308", "[0,0,0,1]")).find("fx must be in (0, 1e6]"),
            std::string::npos);
  EXPECT_NE(CameraErrorOf(camera("417", "[1,2,3,4]")).find("bottom row"), std::string::npos);
  EXPECT_NE(CameraErrorOf(camera("417", "[0,0,0,1.5]")).find("cam_bounds.json"),
            std::string::npos);
  // found by rgbd_fuzz: a number beyond double is nlohmann's out_of_range, not a parse_error
  EXPECT_NE(CameraErrorOf(camera("-0.70e71068", "[0,0,0,1]")).find("not valid JSON"),
            std::string::npos);
}

TEST(Camera, ScaledKeepsRays) {
  Camera c = DefaultCamera();
  Camera h = c.Scaled(0.5);
  EXPECT_EQ(h.width, 320);
  Eigen::Vector3d w(0.03, 0.02, 0.01);
  Eigen::Vector3d a = c.Project(w), b = h.Project(w);
  EXPECT_NEAR((a.x() + 0.5) * 0.5 - 0.5, b.x(), 1e-9);
  EXPECT_NEAR((a.y() + 0.5) * 0.5 - 0.5, b.y(), 1e-9);
}

}  // namespace
}  // namespace refold::perception
