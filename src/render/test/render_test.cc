#include "render/render.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

namespace refold::render {

// Pixels that differ from the plain background and the table grid.
static int ClothPixels(const cv::Mat& panel) {
  int n = 0;
  for (int y = 0; y < panel.rows; ++y)
    for (int x = 0; x < panel.cols; ++x) {
      cv::Vec3b c = panel.at<cv::Vec3b>(y, x);
      bool grey = std::abs(c[0] - c[1]) < 8 && std::abs(c[1] - c[2]) < 8;
      n += !grey;
    }
  return n;
}

TEST(Render, TopPanelCoversTheClothArea) {
  RenderOptions o;
  cv::Mat img = RenderMeshPanels(FlatCloth(), o);
  ASSERT_EQ(img.rows, o.panel_size);
  ASSERT_EQ(img.cols, 2 * o.panel_size + 4);
  cv::Mat top = img(cv::Rect(0, 0, o.panel_size, o.panel_size));
  double side_px = 0.24 / o.extent * o.panel_size;
  EXPECT_NEAR(ClothPixels(top), side_px * side_px, 0.03 * side_px * side_px);
}

TEST(Render, LateralPanelShowsLiftedCloth) {
  RenderOptions o;
  Points flat = FlatCloth(), lifted = FlatCloth();
  for (int r = 0; r < kVertices; ++r) lifted(r, 2) = 0.1f * (lifted(r, 1) + 0.12f);  // a ramp rising away from the viewer
  auto side = [&](const Points& m) {
    cv::Mat img = RenderMeshPanels(m, o);
    return ClothPixels(img(cv::Rect(o.panel_size + 4, 0, o.panel_size, o.panel_size)));
  };
  EXPECT_LT(side(flat), 3 * o.panel_size);  // a line
  EXPECT_GT(side(lifted), 10 * side(flat) / 3);
}

TEST(Render, RejectsBadInput) {
  Points nan = FlatCloth();
  nan(3, 0) = std::nanf("");
  EXPECT_ANY_THROW(RenderMeshPanels(nan));
  RenderOptions o;
  o.panel_size = 3;
  EXPECT_THROWS_MESSAGE(RenderMeshPanels(FlatCloth(), o), std::invalid_argument,
                        "RenderOptions.panel_size must be in [32, 4096]");
}

}  // namespace refold::render
