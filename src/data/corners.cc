#include "data/corners.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace refold::data {

void CornerOptions::Validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("CornerOptions.") + name + " must be > 0");
    }
  };
  positive(pixel, "pixel");
  positive(quality, "quality");
  positive(min_distance, "min_distance");
  positive(convex_radius, "convex_radius");
  positive(vertex_radius, "vertex_radius");
  if (!(snap_pixels >= 0)) throw std::invalid_argument("CornerOptions.snap_pixels must be >= 0");
  if (max_corners < 1) throw std::invalid_argument("CornerOptions.max_corners must be >= 1");
  if (block_size < 3) throw std::invalid_argument("CornerOptions.block_size must be >= 3");
  if (!(max_fill > 0 && max_fill < 1)) {
    throw std::invalid_argument("CornerOptions.max_fill must be in (0, 1)");
  }
}

Silhouette RasterizeSilhouette(const Points& mesh, double pixel) {
  constexpr int kMargin = 8;
  constexpr int kShift = 4;  // sub-pixel vertex positions for fillConvexPoly
  Silhouette s;
  s.pixel = pixel;
  Eigen::Vector2d lo(mesh.col(0).minCoeff(), mesh.col(1).minCoeff());
  Eigen::Vector2d hi(mesh.col(0).maxCoeff(), mesh.col(1).maxCoeff());
  s.origin = lo - Eigen::Vector2d::Constant(kMargin * pixel);
  int cols = static_cast<int>(std::ceil((hi.x() - lo.x()) / pixel)) + 2 * kMargin + 1;
  int rows = static_cast<int>(std::ceil((hi.y() - lo.y()) / pixel)) + 2 * kMargin + 1;
  s.image = cv::Mat::zeros(rows, cols, CV_8UC1);
  const double scale = (1 << kShift) / pixel;
  for (const auto& f : GridFaces()) {
    cv::Point p[3];
    for (int k = 0; k < 3; ++k) {
      // pixel centres sit at half-integers: shift by -0.5 so that rounding covers centres
      double x = (mesh(f[k], 0) - s.origin.x()) * scale - 0.5 * (1 << kShift);
      double y = (mesh(f[k], 1) - s.origin.y()) * scale - 0.5 * (1 << kShift);
      p[k] = cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
    }
    cv::fillConvexPoly(s.image, p, 3, cv::Scalar(255), cv::LINE_8, kShift);
  }
  return s;
}

double Silhouette::FillFraction(const Eigen::Vector2d& xy, double radius) const {
  double cx = (xy.x() - origin.x()) / pixel - 0.5, cy = (xy.y() - origin.y()) / pixel - 0.5;
  double r = radius / pixel;
  int inside = 0, total = 0;
  for (int row = static_cast<int>(std::floor(cy - r)); row <= static_cast<int>(std::ceil(cy + r));
       ++row) {
    for (int col = static_cast<int>(std::floor(cx - r));
         col <= static_cast<int>(std::ceil(cx + r)); ++col) {
      if ((row - cy) * (row - cy) + (col - cx) * (col - cx) > r * r) continue;
      ++total;
      if (row >= 0 && col >= 0 && row < image.rows && col < image.cols &&
          image.at<uint8_t>(row, col)) {
        ++inside;
      }
    }
  }
  return total ? static_cast<double>(inside) / total : 0.0;
}

double Silhouette::BoundaryDistance(const Eigen::Vector2d& xy) const {
  std::vector<std::vector<cv::Point>> contours;
  cv::Mat copy = image.clone();
  cv::findContours(copy, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  double best = std::numeric_limits<double>::infinity();
  for (const auto& c : contours) {
    for (const auto& p : c) best = std::min(best, (PixelCentre(p.y, p.x) - xy).norm());
  }
  return best;
}

int TopmostVertexNear(const Points& mesh, const Eigen::Vector2d& xy, double radius) {
  int best = -1, nearest = 0;
  double best_z = -std::numeric_limits<double>::infinity(), best_d = 0;
  double nearest_d = std::numeric_limits<double>::infinity();
  for (int v = 0; v < mesh.rows(); ++v) {
    double d = (Eigen::Vector2d(mesh(v, 0), mesh(v, 1)) - xy).norm();
    if (d < nearest_d) {
      nearest_d = d;
      nearest = v;
    }
    if (d > radius) continue;
    double z = mesh(v, 2);
    if (best < 0 || z > best_z + 1e-3 || (std::abs(z - best_z) <= 1e-3 && d < best_d)) {
      if (best < 0 || z > best_z + 1e-3) best_z = z;
      best = v;
      best_d = d;
    }
  }
  return best >= 0 ? best : nearest;
}

std::vector<Corner> ConvexCorners(const Points& mesh, const CornerOptions& options) {
  options.Validate();
  Silhouette s = RasterizeSilhouette(mesh, options.pixel);
  std::vector<std::vector<cv::Point>> contours;
  cv::Mat copy = s.image.clone();
  cv::findContours(copy, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<cv::Point> boundary;
  for (const auto& c : contours) boundary.insert(boundary.end(), c.begin(), c.end());
  if (boundary.empty()) return {};

  std::vector<cv::Point2f> detected;
  cv::goodFeaturesToTrack(s.image, detected, options.max_corners, options.quality,
                          options.min_distance / options.pixel, cv::noArray(),
                          options.block_size, false);
  std::vector<Corner> corners;
  for (const auto& d : detected) {
    // snap to the sharpest boundary pixel near the detection (the detector's maximum lies
    // slightly inside the shape, and on a rotated corner not at its tip)
    double best_d = std::numeric_limits<double>::infinity();
    for (const auto& p : boundary) {
      best_d = std::min<double>(best_d, std::hypot(p.x - d.x, p.y - d.y));
    }
    const double reach = best_d + options.snap_pixels;
    Corner c;
    c.fill = 2.0;
    double c_d = 0;
    for (const auto& p : boundary) {
      double dd = std::hypot(p.x - d.x, p.y - d.y);
      if (dd > reach) continue;
      Eigen::Vector2d xy = s.PixelCentre(p.y, p.x);
      double fill = s.FillFraction(xy, options.convex_radius);
      if (fill < c.fill - 1e-12 || (std::abs(fill - c.fill) <= 1e-12 && dd < c_d)) {
        c.fill = fill;
        c.xy = xy;
        c_d = dd;
      }
    }
    if (c.fill >= options.max_fill) continue;  // straight edge or concave corner
    c.vertex = TopmostVertexNear(mesh, c.xy, options.vertex_radius);
    bool duplicate = false;
    for (const Corner& o : corners) {
      duplicate |= o.vertex == c.vertex || (o.xy - c.xy).norm() < options.min_distance;
    }
    if (!duplicate) corners.push_back(c);
  }
  return corners;
}

}  // namespace refold::data
