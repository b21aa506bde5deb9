#include "eval/fold_pictures.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "render/render.h"

namespace refold::eval {

ErrorSeries SeriesOf(const correct::FoldResult& r, const std::string& label, const cv::Scalar& color,
                     bool dashed) {
  ErrorSeries s{label, color, dashed, {}};
  for (const auto& c : r.checks) s.points.emplace_back(c.frame, c.predicted_mse);
  return s;
}

cv::Mat PlotErrors(const std::vector<ErrorSeries>& series, double threshold,
                   const std::string& title) {
  const int w = 640, h = 420, left = 70, right = 20, top = 60, bottom = 50;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double xmax = 10, ymax = threshold * 2;
  for (const auto& s : series) {
    for (auto [f, e] : s.points) {
      xmax = std::max<double>(xmax, f);
      if (std::isfinite(e)) ymax = std::max(ymax, e * 1.1);
    }
  }
  auto px = [&](double f) { return left + (w - left - right) * f / xmax; };
  auto py = [&](double e) { return h - bottom - (h - top - bottom) * std::min(e, ymax) / ymax; };
  const cv::Scalar black(0, 0, 0), grey(180, 180, 180);
  cv::line(img, {left, h - bottom}, {w - right, h - bottom}, black, 1);
  cv::line(img, {left, top}, {left, h - bottom}, black, 1);
  for (int k = 0; k <= 4; ++k) {
    double e = ymax * k / 4;
    int y = static_cast<int>(py(e));
    cv::line(img, {left - 4, y}, {left, y}, black, 1);
    std::ostringstream s;
    s.precision(3);
    s << e;
    cv::putText(img, s.str(), {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
    double f = xmax * k / 4;
    int x = static_cast<int>(px(f));
    cv::line(img, {x, h - bottom}, {x, h - bottom + 4}, black, 1);
    cv::putText(img, std::to_string(static_cast<int>(f)), {x - 10, h - bottom + 18},
                cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
  }
  int ty = static_cast<int>(py(threshold));
  for (int x = left; x < w - right; x += 8) cv::line(img, {x, ty}, {x + 4, ty}, grey, 1);
  cv::putText(img, "threshold", {w - right - 80, ty - 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4, grey, 1,
              cv::LINE_AA);
  cv::putText(img, "frame", {w / 2 - 20, h - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1,
              cv::LINE_AA);
  cv::putText(img, "predicted MSE to goal", {left, 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
              cv::LINE_AA);
  cv::putText(img, title, {left, 33}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  int lx = w - right - 360;  // legend in the top margin, right of the title
  for (const auto& s : series) {
    for (size_t k = 1; k < s.points.size(); ++k) {
      cv::Point a(static_cast<int>(px(s.points[k - 1].first)),
                  static_cast<int>(py(s.points[k - 1].second)));
      cv::Point b(static_cast<int>(px(s.points[k].first)), static_cast<int>(py(s.points[k].second)));
      if (!s.dashed) {
        cv::line(img, a, b, s.color, 2, cv::LINE_AA);
      } else {
        for (int q = 0; q < 10; q += 2) {
          cv::Point p0 = a + (b - a) * (q / 10.0), p1 = a + (b - a) * ((q + 1) / 10.0);
          cv::line(img, p0, p1, s.color, 2, cv::LINE_AA);
        }
      }
    }
    for (auto [f, e] : s.points) {
      cv::circle(img, {static_cast<int>(px(f)), static_cast<int>(py(e))}, 3, s.color, -1,
                 cv::LINE_AA);
    }
    cv::line(img, {lx, 48}, {lx + 30, 48}, s.color, 2);
    cv::putText(img, s.label, {lx + 35, 52}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
    lx += 180;
  }
  return img;
}

cv::Mat Filmstrip(const correct::FoldResult& r, const Points& goal, int count, const std::string& title) {
  std::vector<cv::Mat> panels;
  const int n = static_cast<int>(r.snapshots.size());
  render::RenderOptions ro;
  ro.panel_size = 200;
  ro.extent = 0.40;
  ro.fixed_centre = true;
  std::vector<int> picks;
  if (n > 0) {
    for (int k = 0; k < std::min(count, n); ++k) {
      int idx = count <= 1 ? n - 1 : static_cast<int>(std::lround(k * (n - 1.0) / (count - 1)));
      if (picks.empty() || picks.back() != idx) picks.push_back(idx);
    }
  }
  for (int idx : picks) {
    ro.title = "frame " + std::to_string(r.snapshots[idx].first);
    panels.push_back(render::RenderMeshPanels(r.snapshots[idx].second, ro));
  }
  ro.title = "goal";
  panels.push_back(render::RenderMeshPanels(goal, ro));
  return render::Caption(render::Tile(panels), title);
}

}  // namespace refold::eval
