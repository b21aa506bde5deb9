#include "render/plot.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "core/error.h"

namespace refold::render {

cv::Mat PlotLogLog(const std::vector<PlotSeries>& series, const std::string& x_label,
                   const std::string& y_label, const std::string& title) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = 0, y0 = x0, y1 = 0;
  for (const auto& s : series) {
    for (auto [x, y] : s.points) {
      if (!(x > 0 && y > 0) || !std::isfinite(x) || !std::isfinite(y)) continue;
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  }
  if (!(x1 > 0)) throw std::invalid_argument("PlotLogLog: no positive point to plot");
  // whole decades around the data (at least one decade on each axis)
  const double lx0 = std::floor(std::log10(x0)), lx1 = std::max(lx0 + 1, std::ceil(std::log10(x1)));
  const double ly0 = std::floor(std::log10(y0)), ly1 = std::max(ly0 + 1, std::ceil(std::log10(y1)));
  const int w = 640, h = 440, left = 70, right = 20, top = 60, bottom = 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x) { return left + (w - left - right) * (std::log10(x) - lx0) / (lx1 - lx0); };
  auto py = [&](double y) { return h - bottom - (h - top - bottom) * (std::log10(y) - ly0) / (ly1 - ly0); };
  const cv::Scalar black(0, 0, 0), grey(215, 215, 215);
  auto text = [&](const std::string& t, int x, int y, double scale = 0.42) {
    cv::putText(img, t, {x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, black, 1, cv::LINE_AA);
  };
  for (double d = lx0; d <= lx1 + 1e-9; d += 1) {
    for (int m = 1; m < 10 && d + std::log10(m) <= lx1 + 1e-9; ++m) {
      const int x = static_cast<int>(px(m * std::pow(10, d)));
      cv::line(img, {x, top}, {x, h - bottom}, grey, 1);
    }
    std::ostringstream s;
    s << "1e" << static_cast<int>(d);
    text(s.str(), static_cast<int>(px(std::pow(10, d))) - 12, h - bottom + 18);
  }
  for (double d = ly0; d <= ly1 + 1e-9; d += 1) {
    for (int m = 1; m < 10 && d + std::log10(m) <= ly1 + 1e-9; ++m) {
      const double y = m * std::pow(10, d);
      const int yy = static_cast<int>(py(y));
      cv::line(img, {left, yy}, {w - right, yy}, grey, 1);
      if (m == 1 || m == 2 || m == 5) {
        std::ostringstream s;
        s << y;
        text(s.str(), 5, yy + 4);
      }
    }
  }
  cv::rectangle(img, {left, top}, {w - right, h - bottom}, black, 1);
  text(x_label, w / 2 - 40, h - 12, 0.5);
  text(y_label, left, 16, 0.45);
  text(title, left, 33, 0.45);
  int ly = 48;
  for (const auto& s : series) {
    std::vector<cv::Point> pts;
    for (auto [x, y] : s.points) {
      if (!(x > 0 && y > 0) || !std::isfinite(x) || !std::isfinite(y)) continue;
      pts.emplace_back(static_cast<int>(px(x)), static_cast<int>(py(y)));
    }
    for (size_t k = 1; k < pts.size(); ++k) cv::line(img, pts[k - 1], pts[k], s.color, 2, cv::LINE_AA);
    for (const auto& p : pts) cv::circle(img, p, 2, s.color, -1, cv::LINE_AA);
    cv::line(img, {w - right - 250, ly}, {w - right - 220, ly}, s.color, 2);
    text(s.label, w - right - 215, ly + 4);
    ly += 14;
  }
  return img;
}

std::vector<std::pair<double, double>> ReadCsvColumns(const std::string& path,
                                                      const std::string& x_column,
                                                      const std::string& y_column) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the file");
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ": empty file (no header row)");
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    return cells;
  };
  const auto header = split(line);
  auto column = [&](const std::string& name) {
    auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(path + ": no column '" + name + "' (header: " + line + ")");
    return static_cast<size_t>(it - header.begin());
  };
  const size_t cx = column(x_column), cy = column(y_column);
  std::vector<std::pair<double, double>> points;
  for (int row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    const auto cells = split(line);
    auto number = [&](size_t c) {
      try {
        size_t used = 0;
        const double v = std::stod(cells.at(c), &used);
        if (used != cells.at(c).size()) throw std::invalid_argument("trailing");
        return v;
      } catch (const std::exception&) {
        throw InputError(path + ": row " + std::to_string(row) + " column " + std::to_string(c + 1) +
                         " is not a number");
      }
    };
    points.emplace_back(number(cx), number(cy));
  }
  return points;
}

}  // namespace refold::render
