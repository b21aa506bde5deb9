#include "perception/raster.h"

#include <algorithm>
#include <cmath>

namespace refold::perception {

void ZBuffer::Reset(int x0, int y0, int w, int h) {
  x0_ = x0;
  y0_ = y0;
  w_ = std::max(w, 0);
  h_ = std::max(h, 0);
  z_.assign(static_cast<size_t>(w_) * h_, kFar);
  id_.assign(static_cast<size_t>(w_) * h_, -1);
}

void ZBuffer::DrawTriangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                           const Eigen::Vector3f& c, int32_t id, float near) {
  if (!(a.z() > near && b.z() > near && c.z() > near)) return;
  const float area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
  if (!(std::abs(area) > 1e-12f)) return;
  int xa = std::max(x0_, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
  int xb = std::min(x0_ + w_ - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
  int ya = std::max(y0_, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
  int yb = std::min(y0_ + h_ - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
  if (xa > xb || ya > yb) return;
  const float inv_area = 1.0f / area;
  const float iza = 1.0f / a.z(), izb = 1.0f / b.z(), izc = 1.0f / c.z();
  // barycentric weights are affine in (x, y): l = l(xa, y) + dx * x-step
  const float l0x = (b.y() - c.y()) * inv_area, l1x = (c.y() - a.y()) * inv_area;
  const float eps = -1e-6f;
  for (int y = ya; y <= yb; ++y) {
    const float py = static_cast<float>(y);
    const float pxa = static_cast<float>(xa);
    float l0 = ((b.x() - pxa) * (c.y() - py) - (b.y() - py) * (c.x() - pxa)) * inv_area;
    float l1 = ((c.x() - pxa) * (a.y() - py) - (c.y() - py) * (a.x() - pxa)) * inv_area;
    float* zrow = &z_[(y - y0_) * w_ - x0_];
    int32_t* irow = &id_[(y - y0_) * w_ - x0_];
    for (int x = xa; x <= xb; ++x, l0 += l0x, l1 += l1x) {
      const float l2 = 1.0f - l0 - l1;
      if (l0 < eps || l1 < eps || l2 < eps) continue;
      const float z = 1.0f / (l0 * iza + l1 * izb + l2 * izc);
      if (z < zrow[x]) {
        zrow[x] = z;
        irow[x] = id;
      }
    }
  }
}

}  // namespace refold::perception
