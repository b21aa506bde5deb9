#include "estimate/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace refold::estimate {

PointGrid::PointGrid(const Points& points, double radius)
    : points_(points), radius2_(static_cast<float>(radius * radius)) {
  if (!(radius > 0) || !std::isfinite(radius)) {
    throw std::invalid_argument("PointGrid: radius must be finite and > 0");
  }
  if (points.rows() == 0) return;
  if (!points.allFinite()) throw std::invalid_argument("PointGrid: the points must be finite");
  const Eigen::RowVector3d lo = points.colwise().minCoeff().cast<double>();
  const Eigen::RowVector3d hi = points.colwise().maxCoeff().cast<double>();
  // cells a hair bigger than a quarter of the radius, so that a point whose float distance
  // rounds to the radius still lies within four cells; bigger where the points spread so far
  // that the cells would outnumber them by far (a coarser grid is as exact, only slower).
  // Cells of a quarter radius: a query on a cloth's surface cloud usually finds its nearest
  // point in its own cell's ring, and stops there (Nearest).
  double cell = radius * (1 + 1e-5) / kFinestRings;
  rings_ = kFinestRings;
  const double cells_wanted = 8.0 * points.rows() + 4096;
  while ((std::floor((hi[0] - lo[0]) / cell) + 1) * (std::floor((hi[1] - lo[1]) / cell) + 1) *
             (std::floor((hi[2] - lo[2]) / cell) + 1) > cells_wanted) {
    cell *= 2;
    rings_ = std::max(1, rings_ / 2);
  }
  cell_ = cell;
  origin_ = lo;
  for (int a = 0; a < 3; ++a) dims_[a] = static_cast<int>(std::floor((hi[a] - lo[a]) / cell)) + 1;
  // counting sort by cell: each cell's rows in ascending order
  std::vector<int> cell_of(points.rows());
  starts_.assign(static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
  for (int q = 0; q < points.rows(); ++q) {
    const auto c = Cell(points.row(q));
    cell_of[q] = (c[0] * dims_[1] + c[1]) * dims_[2] + c[2];
    ++starts_[cell_of[q] + 1];
  }
  for (size_t k = 1; k < starts_.size(); ++k) starts_[k] += starts_[k - 1];
  rows_.resize(points.rows());
  std::vector<int> fill(starts_.begin(), starts_.end() - 1);
  for (int q = 0; q < points.rows(); ++q) rows_[fill[cell_of[q]]++] = q;
}

std::array<int, 3> PointGrid::Cell(const Eigen::RowVector3f& p) const {
  std::array<int, 3> c;
  for (int a = 0; a < 3; ++a) {
    const double u = std::floor((p[a] - origin_[a]) / cell_);
    c[a] = static_cast<int>(std::clamp(u, -1.0, static_cast<double>(dims_[a])));
  }
  return c;
}

void PointGrid::ScanCells(const Eigen::RowVector3f& p, int i, int j, int k0, int k1, float* best,
                          int* arg) const {
  if (i < 0 || i >= dims_[0] || j < 0 || j >= dims_[1]) return;
  k0 = std::max(k0, 0);
  k1 = std::min(k1, dims_[2] - 1);
  if (k0 > k1) return;
  // the cells k0..k1 of this column are contiguous, their rows ascending within each
  const int first = (i * dims_[1] + j) * dims_[2];
  for (int r = starts_[first + k0]; r < starts_[first + k1 + 1]; ++r) {
    const int q = rows_[r];
    const float d = (points_.row(q) - p).squaredNorm();
    if (d < *best || (d == *best && q < *arg)) *best = d, *arg = q;
  }
}

std::pair<int, float> PointGrid::Nearest(const Eigen::RowVector3f& p) const {
  float best = std::numeric_limits<float>::infinity();
  int arg = -1;
  if (rows_.empty() || !p.allFinite()) return {-1, best};
  const auto c = Cell(p);
  // rings of cells around p's own: ring r holds the cells whose largest index offset is r
  for (int r = 0; r <= rings_; ++r) {
    for (int di = -r; di <= r; ++di) {
      for (int dj = -r; dj <= r; ++dj) {
        if (std::max(std::abs(di), std::abs(dj)) == r) {  // the whole column of the ring
          ScanCells(p, c[0] + di, c[1] + dj, c[2] - r, c[2] + r, &best, &arg);
        } else {  // inside the ring: only its top and bottom cells
          ScanCells(p, c[0] + di, c[1] + dj, c[2] - r, c[2] - r, &best, &arg);
          if (r > 0) ScanCells(p, c[0] + di, c[1] + dj, c[2] + r, c[2] + r, &best, &arg);
        }
      }
    }
    if (r == rings_ || best == std::numeric_limits<float>::infinity()) continue;
    // every point not yet seen lies outside the box of the cells c - r .. c + r: stop when
    // p is farther from that box's faces than from the best point (with a margin for the
    // float rounding of the distances, so ties are still found)
    double gap = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const double lo = origin_[a] + (c[a] - r) * cell_, hi = origin_[a] + (c[a] + r + 1) * cell_;
      gap = std::min({gap, p[a] - lo, hi - p[a]});
    }
    if (gap > 0 && gap * gap * (1 - 1e-4) > best) break;
  }
  if (best > radius2_) return {-1, std::numeric_limits<float>::infinity()};
  return {arg, best};
}

std::pair<int, float> NearestByScan(const Eigen::RowVector3f& p, const Points& among) {
  float best = std::numeric_limits<float>::infinity();
  int arg = -1;
  for (int k = 0; k < among.rows(); ++k) {
    const float d = (among.row(k) - p).squaredNorm();
    if (d < best) best = d, arg = k;
  }
  return {arg, best};
}

}  // namespace refold::estimate
