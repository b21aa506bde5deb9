#include "perception/rgbd_render.h"
#include "perception/raster.h"
#include "perception/segment.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/rng.h"
#include "perception/test/test_scenes.h"

namespace refold::perception {
namespace {

using testing::FlatScene;
using testing::LiftedCornerScene;
using testing::TestScene;

TEST(RenderRgbd, FlatClothDepthMatchesGeometry) {
  Camera cam = DefaultCamera();
  RgbdOptions o;
  o.noise = false;
  RgbdFrame f = RenderRgbd(FlatCloth(), {}, cam, o);
  ASSERT_EQ(f.color.type(), CV_8UC3);
  ASSERT_EQ(f.depth.type(), CV_16UC1);
  ASSERT_EQ(f.depth.cols, 640);
  ASSERT_EQ(f.depth.rows, 576);
  // the image centre sees the cloth centre (the world origin) at 0.8485 m
  EXPECT_EQ(f.cloth_mask.at<uint8_t>(287, 319), 255);
  EXPECT_NEAR(f.depth.at<uint16_t>(288, 320), 849, 2);
  // the cloth covers roughly 0.24 m * 417 / 0.85 wide
  cv::Rect box = cv::boundingRect(f.cloth_mask);
  EXPECT_NEAR(box.width, 125, 12);  // the near edge looks wider
  // cloth and table differ in colour
  cv::Scalar cloth = cv::mean(f.color, f.cloth_mask);
  cv::Scalar table = cv::mean(f.color, f.material == static_cast<int>(SceneMaterial::kTable));
  EXPECT_GT(cv::norm(cloth - table), 60.0);
}

// A cloth-only render is the full one on the cloth's pixels (depth, material, mask) and empty
// elsewhere, so the cloth's back-projection is the same; with noise it is refused.
TEST(RenderRgbd, ClothOnlyIsTheFullRenderOnTheClothsPixels) {
  Camera cam = DefaultCamera();
  const TestScene scene = LiftedCornerScene();
  RgbdOptions o;
  o.noise = false;
  const RgbdFrame full = RenderRgbd(scene.mesh, scene.grippers, cam, o);
  o.cloth_only = true;
  const RgbdFrame cloth = RenderRgbd(scene.mesh, scene.grippers, cam, o);
  ASSERT_GT(cv::countNonZero(full.cloth_mask), 1000);
  EXPECT_EQ(cv::norm(full.cloth_mask, cloth.cloth_mask, cv::NORM_L1), 0.0);
  cv::Mat depth_full, depth_cloth, material_full, material_cloth;
  full.depth.copyTo(depth_full, full.cloth_mask);
  cloth.depth.copyTo(depth_cloth, full.cloth_mask);
  full.material.copyTo(material_full, full.cloth_mask);
  cloth.material.copyTo(material_cloth, full.cloth_mask);
  EXPECT_EQ(cv::norm(depth_full, depth_cloth, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(material_full, material_cloth, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(cloth.color, cv::NORM_L1), 0.0);
  // the table is left out: far fewer pixels have depth
  EXPECT_LT(cv::countNonZero(cloth.depth), cv::countNonZero(full.depth) / 4);
  const Points a = BackProjectMask(full.depth, full.cloth_mask, cam, {}, scene.grippers);
  const Points b = BackProjectMask(cloth.depth, cloth.cloth_mask, cam, {}, scene.grippers);
  ASSERT_GT(a.rows(), 500);
  ASSERT_EQ(a.rows(), b.rows());
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0f);
  o.noise = true;
  EXPECT_THROWS_MESSAGE(RenderRgbd(scene.mesh, scene.grippers, cam, o), std::invalid_argument,
                        "RgbdOptions.cloth_only needs noise off");
}

// RenderRgbd's z-buffer covers only the triangles' bounding box: a buffer over that box draws
// what a buffer over the whole frame does there, bit for bit, also for triangles that leave
// the frame, and the whole frame's has nothing outside it.
TEST(ZBuffer, ABufferOverTheTrianglesBoxDrawsWhatTheWholeFramesDoes) {
  const int width = 640, height = 576;
  Rng rng(11);
  std::vector<std::array<Eigen::Vector3f, 3>> tris;
  float lo_x = 1e9f, lo_y = 1e9f, hi_x = -1e9f, hi_y = -1e9f;
  for (int t = 0; t < 300; ++t) {
    const Eigen::Vector3f c(static_cast<float>(rng.Uniform(-40, 260)),
                            static_cast<float>(rng.Uniform(-40, 200)),
                            static_cast<float>(rng.Uniform(0.5, 1.5)));
    std::array<Eigen::Vector3f, 3> tri;
    for (auto& v : tri) {
      v = c + Eigen::Vector3f(static_cast<float>(rng.Uniform(-15, 15)),
                              static_cast<float>(rng.Uniform(-15, 15)),
                              static_cast<float>(rng.Uniform(-0.1, 0.1)));
      lo_x = std::min(lo_x, v.x()), hi_x = std::max(hi_x, v.x());
      lo_y = std::min(lo_y, v.y()), hi_y = std::max(hi_y, v.y());
    }
    tris.push_back(tri);
  }
  ZBuffer whole, box;
  whole.Reset(0, 0, width, height);
  const int x0 = std::max(0, static_cast<int>(std::floor(lo_x)));
  const int y0 = std::max(0, static_cast<int>(std::floor(lo_y)));
  const int x1 = std::min(width, static_cast<int>(std::ceil(hi_x)) + 1);
  const int y1 = std::min(height, static_cast<int>(std::ceil(hi_y)) + 1);
  box.Reset(x0, y0, x1 - x0, y1 - y0);
  for (size_t t = 0; t < tris.size(); ++t) {
    whole.DrawTriangle(tris[t][0], tris[t][1], tris[t][2], static_cast<int32_t>(t));
    box.DrawTriangle(tris[t][0], tris[t][1], tris[t][2], static_cast<int32_t>(t));
  }
  int drawn = 0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (box.Contains(x, y)) {
        ASSERT_EQ(box.Id(x, y), whole.Id(x, y)) << x << " " << y;
        ASSERT_EQ(box.Depth(x, y), whole.Depth(x, y)) << x << " " << y;
        drawn += whole.Id(x, y) >= 0;
      } else {
        ASSERT_EQ(whole.Id(x, y), -1) << x << " " << y;
      }
    }
  }
  EXPECT_GT(drawn, 10000);
  EXPECT_EQ(box.x0(), 0);  // the triangles left the frame on the left and at the top
  EXPECT_EQ(box.y0(), 0);
}

TEST(RenderRgbd, NoiseIsSeededAndGrowsWithRange) {
  Camera cam = DefaultCamera();
  RgbdOptions o;
  o.seed = 3;
  Points mesh = FlatCloth();
  RgbdFrame a = RenderRgbd(mesh, {}, cam, o), b = RenderRgbd(mesh, {}, cam, o);
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_L1), 0.0);
  o.seed = 4;
  RgbdFrame c = RenderRgbd(mesh, {}, cam, o);
  EXPECT_GT(cv::norm(a.depth, c.depth, cv::NORM_L1), 0.0);
  RgbdOptions clean;
  clean.noise = false;
  RgbdFrame t = RenderRgbd(mesh, {}, cam, clean);
  // residual std on the table near the bottom (near) and the top (far) of the image
  auto stdev = [&](int y0, int y1) {
    double s = 0, s2 = 0;
    int n = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = 200; x < 440; ++x) {
        if (t.material.at<uint8_t>(y, x) != static_cast<int>(SceneMaterial::kTable)) continue;
        if (!a.depth.at<uint16_t>(y, x)) continue;
        double d = a.depth.at<uint16_t>(y, x) - double(t.depth.at<uint16_t>(y, x));
        s += d;
        s2 += d * d;
        ++n;
      }
    }
    return std::sqrt(s2 / n - (s / n) * (s / n));
  };
  double near = stdev(470, 505), far = stdev(165, 200);
  EXPECT_GT(far, near);
  EXPECT_GT(near, 0.5);
  EXPECT_LT(far, 8.0);
}

TEST(RenderRgbd, GripperOccludesTheCloth) {
  Camera cam = DefaultCamera();
  RgbdOptions o;
  o.noise = false;
  auto s = LiftedCornerScene();
  RgbdFrame with = RenderRgbd(s.mesh, s.grippers, cam, o);
  RgbdFrame without = RenderRgbd(s.mesh, {}, cam, o);
  const int a = cv::countNonZero(with.cloth_mask), b = cv::countNonZero(without.cloth_mask);
  EXPECT_LT(a, b - 100);
  EXPECT_GT(cv::countNonZero(with.material == static_cast<int>(SceneMaterial::kGripper)), 100);
  EXPECT_GT(cv::countNonZero(with.material == static_cast<int>(SceneMaterial::kArm)), 500);
}

TEST(RenderRgbd, GrazingSurfacesLoseDepth) {
  // a vertical cloth wall facing sideways: seen at grazing incidence
  Points wall(kVertices, 3);
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      wall.row(VertexIndex(i, j)) << static_cast<float>(0.12 * GeodesicCoord(i)),
          static_cast<float>(0.012 * GeodesicCoord(i)),
          static_cast<float>(0.06 * (GeodesicCoord(j) + 1.0));
    }
  }
  Camera cam = DefaultCamera();
  RgbdFrame f = RenderRgbd(wall, {}, cam, RgbdOptions{});
  const int cloth = cv::countNonZero(f.cloth_mask);
  const int missing = cv::countNonZero(f.cloth_mask & (f.depth == 0));
  ASSERT_GT(cloth, 10);
  EXPECT_GT(missing, cloth / 2);
}

}  // namespace
}  // namespace refold::perception
