#include "render/render.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/normalize.h"

namespace refold::render {
namespace {

// An orthographic view: world point -> (column, row, depth); smaller depth is nearer.
struct View {
  Eigen::Vector3d right, down, forward;  // image axes in world coordinates
  Eigen::Vector3d origin;                // world point at the panel centre
  double pixels_per_m;
  int size;
  Eigen::Vector3d Project(const Eigen::Vector3d& p) const {
    Eigen::Vector3d q = p - origin;
    return {size / 2.0 + q.dot(right) * pixels_per_m, size / 2.0 + q.dot(down) * pixels_per_m,
            q.dot(forward)};
  }
};

View TopView(const Eigen::Vector2d& c, const RenderOptions& o) {
  return {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}, {c.x(), c.y(), 0}, o.panel_size / o.extent,
          o.panel_size};
}

// seen from -y: x to the right, z up; the table sits near the bottom of the panel
View SideView(const Eigen::Vector2d& c, const RenderOptions& o) {
  return {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}, {c.x(), 0, 0.4 * o.extent}, o.panel_size / o.extent,
          o.panel_size};
}

// Texture by geodesic coordinates: hue follows u, a checker of 4x4 squares shows v.
cv::Vec3d ClothColour(double u, double v) {
  int cu = static_cast<int>(std::floor((u + 1) * 2)), cv_ = static_cast<int>(std::floor((v + 1) * 2));
  double t = (u + 1) / 2;
  cv::Vec3d warm(60, 110, 230), cool(200, 140, 60);  // BGR
  cv::Vec3d base = warm * (1 - t) + cool * t;
  return ((cu + cv_) & 1) ? base * 0.75 : base;
}

void DrawBackground(cv::Mat& img, const View& view, bool side) {
  img.setTo(cv::Scalar(245, 245, 245));
  if (side) {
    int row = static_cast<int>(std::lround(view.Project({0, 0, 0}).y()));
    cv::rectangle(img, cv::Point(0, row), cv::Point(img.cols, img.rows), cv::Scalar(212, 212, 212),
                  cv::FILLED);
    cv::line(img, cv::Point(0, row), cv::Point(img.cols, row), cv::Scalar(120, 120, 120), 1);
  } else {
    // 5 cm grid on the table
    for (int k = -20; k <= 20; ++k) {
      Eigen::Vector3d a = view.Project({view.origin.x() + 0.05 * k - std::fmod(view.origin.x(), 0.05), 0, 0});
      Eigen::Vector3d b = view.Project({0, view.origin.y() + 0.05 * k - std::fmod(view.origin.y(), 0.05), 0});
      cv::line(img, cv::Point(static_cast<int>(a.x()), 0), cv::Point(static_cast<int>(a.x()), img.rows),
               cv::Scalar(228, 228, 228), 1);
      cv::line(img, cv::Point(0, static_cast<int>(b.y())), cv::Point(img.cols, static_cast<int>(b.y())),
               cv::Scalar(228, 228, 228), 1);
    }
  }
}

void RasterizeMesh(cv::Mat& img, const Points& mesh, const View& view) {
  std::vector<float> zbuf(static_cast<size_t>(img.rows) * img.cols,
                          std::numeric_limits<float>::infinity());
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.4, 1.0).normalized();
  std::vector<Eigen::Vector3d> proj(mesh.rows());
  for (int r = 0; r < mesh.rows(); ++r) proj[r] = view.Project(mesh.row(r).cast<double>());
  for (const auto& f : GridFaces()) {
    Eigen::Vector3d w[3], p[3];
    for (int k = 0; k < 3; ++k) {
      w[k] = mesh.row(f[k]).cast<double>();
      p[k] = proj[f[k]];
    }
    Eigen::Vector3d n = (w[1] - w[0]).cross(w[2] - w[0]);
    if (n.norm() < 1e-15) continue;
    n.normalize();
    double shade = 0.35 + 0.65 * std::abs(n.dot(light));  // two-sided
    double area = (p[1].x() - p[0].x()) * (p[2].y() - p[0].y()) - (p[1].y() - p[0].y()) * (p[2].x() - p[0].x());
    if (std::abs(area) < 1e-12) continue;
    int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()}))));
    int x1 = std::min(img.cols - 1, static_cast<int>(std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()}))));
    int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()}))));
    int y1 = std::min(img.rows - 1, static_cast<int>(std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()}))));
    Eigen::Vector2d g[3];
    for (int k = 0; k < 3; ++k) g[k] = Geodesic(f[k]);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        double px = x + 0.5, py = y + 0.5;
        double b0 = ((p[1].x() - px) * (p[2].y() - py) - (p[1].y() - py) * (p[2].x() - px)) / area;
        double b1 = ((p[2].x() - px) * (p[0].y() - py) - (p[2].y() - py) * (p[0].x() - px)) / area;
        double b2 = 1 - b0 - b1;
        if (b0 < 0 || b1 < 0 || b2 < 0) continue;
        float depth = static_cast<float>(b0 * p[0].z() + b1 * p[1].z() + b2 * p[2].z());
        float& zb = zbuf[static_cast<size_t>(y) * img.cols + x];
        if (depth >= zb) continue;
        zb = depth;
        Eigen::Vector2d uv = b0 * g[0] + b1 * g[1] + b2 * g[2];
        cv::Vec3d c = ClothColour(uv.x(), uv.y()) * shade;
        img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                                            cv::saturate_cast<uchar>(c[2]));
      }
    }
  }
}

void DrawMarkers(cv::Mat& img, const View& view, const std::vector<Eigen::Vector3d>& markers) {
  for (size_t k = 0; k < markers.size(); ++k) {
    Eigen::Vector3d p = view.Project(markers[k]);
    cv::Point c(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
    cv::circle(img, c, 6, cv::Scalar(20, 20, 20), 2, cv::LINE_AA);
    cv::circle(img, c, 3, k == 0 ? cv::Scalar(40, 40, 220) : cv::Scalar(220, 60, 40), cv::FILLED,
               cv::LINE_AA);
  }
}

Eigen::Vector2d PanelCentre(const Points& pts, const RenderOptions& o) {
  if (o.fixed_centre || pts.rows() == 0) return o.centre;
  return XyBoxCentre(pts);
}

cv::Mat TwoPanels(const Points& pts, const RenderOptions& o,
                  const std::function<void(cv::Mat&, const View&)>& draw) {
  o.Validate();
  CheckFinite(pts, "render input");
  Eigen::Vector2d c = PanelCentre(pts, o);
  cv::Mat top(o.panel_size, o.panel_size, CV_8UC3), side(o.panel_size, o.panel_size, CV_8UC3);
  View tv = TopView(c, o), sv = SideView(c, o);
  DrawBackground(top, tv, false);
  DrawBackground(side, sv, true);
  draw(top, tv);
  draw(side, sv);
  DrawMarkers(top, tv, o.markers);
  DrawMarkers(side, sv, o.markers);
  cv::putText(top, "top", cv::Point(6, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(90, 90, 90), 1, cv::LINE_AA);
  cv::putText(side, "side (from -y)", cv::Point(6, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(90, 90, 90), 1,
              cv::LINE_AA);
  cv::Mat out;
  cv::hconcat(std::vector<cv::Mat>{top, cv::Mat(o.panel_size, 4, CV_8UC3, cv::Scalar(255, 255, 255)), side}, out);
  if (!o.title.empty()) {
    cv::Mat band(28, out.cols, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(band, o.title, cv::Point(6, 19), cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::vconcat(band, out, out);
  }
  return out;
}

}  // namespace

void RenderOptions::Validate() const {
  if (panel_size < 32 || panel_size > 4096)
    throw std::invalid_argument("RenderOptions.panel_size must be in [32, 4096]");
  if (!(extent > 0)) throw std::invalid_argument("RenderOptions.extent must be > 0 (meters)");
}

cv::Mat RenderMeshPanels(const Points& mesh, const RenderOptions& options) {
  CheckGridMesh(mesh, "mesh to render");
  return TwoPanels(mesh, options, [&](cv::Mat& img, const View& v) { RasterizeMesh(img, mesh, v); });
}

cv::Mat RenderPointPanels(const Points& points, const RenderOptions& options) {
  return TwoPanels(points, options, [&](cv::Mat& img, const View& v) {
    // far points first so near ones stay on top
    std::vector<std::pair<double, int>> order;
    for (int r = 0; r < points.rows(); ++r) order.push_back({-v.Project(points.row(r).cast<double>()).z(), r});
    std::sort(order.begin(), order.end());
    for (auto [neg_depth, r] : order) {
      Eigen::Vector3d p = v.Project(points.row(r).cast<double>());
      double t = std::clamp(points(r, 2) / 0.08, 0.0, 1.0);
      cv::Scalar c(200 * (1 - t) + 30 * t, 120, 40 * (1 - t) + 220 * t);
      cv::circle(img, cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())), 1, c, cv::FILLED);
    }
  });
}

cv::Mat Tile(const std::vector<cv::Mat>& images, bool vertical) {
  if (images.empty()) throw std::invalid_argument("Tile: no images");
  int w = 0, h = 0;
  for (const auto& m : images) {
    w = std::max(w, m.cols);
    h = std::max(h, m.rows);
  }
  std::vector<cv::Mat> padded;
  for (const auto& m : images) {
    cv::Mat p(vertical ? m.rows : h, vertical ? w : m.cols, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::Mat src = m;
    if (m.type() != CV_8UC3) cv::cvtColor(m, src, cv::COLOR_GRAY2BGR);
    src.copyTo(p(cv::Rect(0, 0, src.cols, src.rows)));
    padded.push_back(p);
  }
  cv::Mat out;
  if (vertical) cv::vconcat(padded, out);
  else cv::hconcat(padded, out);
  return out;
}

cv::Mat Caption(const cv::Mat& image, const std::string& text) {
  cv::Mat band(26, image.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(band, text, cv::Point(6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::Mat out;
  cv::vconcat(image, band, out);
  return out;
}

void WritePng(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> buf;
  if (image.empty() || !cv::imencode(".png", image, buf)) {
    throw InputError("cannot encode PNG for " + path);
  }
  AtomicWriteString(path, std::string(buf.begin(), buf.end()));
}

}  // namespace refold::render
