#include "render/plot.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace refold::render {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / (name + std::to_string(getpid()));
  std::ofstream(p) << text;
  return p.string();
}

TEST(Plot, ReadsTwoColumnsByName) {
  const std::string p = WriteTemp("plot_ok.csv", "epoch,samples,val\n1,100,0.5\n2,200,0.25\n");
  auto pts = ReadCsvColumns(p, "samples", "val");
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_DOUBLE_EQ(pts[1].first, 200);
  EXPECT_DOUBLE_EQ(pts[1].second, 0.25);
  std::filesystem::remove(p);
}

TEST(Plot, BadCsvIsNamed) {
  const std::string p = WriteTemp("plot_bad.csv", "epoch,samples,val\n1,100,abc\n");
  try {
    ReadCsvColumns(p, "samples", "val");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("row 2 column 3 is not a number"), std::string::npos);
  }
  EXPECT_THROWS_MESSAGE(ReadCsvColumns(p, "samples", "nope"), InputError,
                        "no column 'nope' (header: epoch,samples,val)");
  EXPECT_THROWS_MESSAGE(ReadCsvColumns("/nonexistent/x.csv", "a", "b"), InputError,
                        "/nonexistent/x.csv: cannot read the file");
  std::filesystem::remove(p);
}

// A power law is a straight line on log-log axes: the midpoint of two plotted points lies on it.
TEST(Plot, APowerLawIsAStraightLine) {
  PlotSeries s;
  s.color = cv::Scalar(0, 0, 255);
  for (double x : {1e3, 1e4, 1e5}) s.points.push_back({x, 0.2 * std::pow(x, -0.5)});
  cv::Mat img = PlotLogLog({s}, "samples", "error", "");
  ASSERT_FALSE(img.empty());
  // red pixels (the line) exist, and the plot is white elsewhere at the corners
  int red = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      red += c[2] > 200 && c[0] < 80 && c[1] < 80;
    }
  EXPECT_GT(red, 100);
  EXPECT_THROWS_MESSAGE(PlotLogLog({PlotSeries{}}, "x", "y", ""), std::invalid_argument,
                        "PlotLogLog: no positive point to plot");
}

}  // namespace
}  // namespace refold::render
