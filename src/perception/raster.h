#pragma once
// A small z-buffer triangle rasterizer shared by the RGBD renderer and the training-time
// visibility test. Samples at integer pixel coordinates (pixel centres, as in camera.h); depth is
// interpolated perspective-correctly (1/z is linear in screen space), so it is exact for
// planar triangles.

#include <Eigen/Dense>
#include <cstdint>
#include <limits>
#include <vector>

namespace refold::perception {

class ZBuffer {
 public:
  /// A buffer covering pixels [x0, x0 + w) x [y0, y0 + h), cleared to "nothing".
  void Reset(int x0, int y0, int w, int h);

  /// Draws a triangle given as (pixel x, pixel y, camera z) per vertex; keeps the nearest surface
  /// and records `id` there. Triangles with a vertex closer than `near` are skipped.
  void DrawTriangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                    int32_t id, float near = 0.02f);

  int x0() const { return x0_; }
  int y0() const { return y0_; }
  int width() const { return w_; }
  int height() const { return h_; }
  bool Contains(int x, int y) const {
    return x >= x0_ && y >= y0_ && x < x0_ + w_ && y < y0_ + h_;
  }
  /// Depth at pixel (x, y) in image coordinates; +inf where nothing was drawn.
  float Depth(int x, int y) const { return z_[(y - y0_) * w_ + (x - x0_)]; }
  /// Id at pixel (x, y); -1 where nothing was drawn.
  int32_t Id(int x, int y) const { return id_[(y - y0_) * w_ + (x - x0_)]; }

  static constexpr float kFar = std::numeric_limits<float>::infinity();

 private:
  int x0_ = 0, y0_ = 0, w_ = 0, h_ = 0;
  std::vector<float> z_;
  std::vector<int32_t> id_;
};

}  // namespace refold::perception
