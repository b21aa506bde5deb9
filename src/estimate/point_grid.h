#pragma once
// Nearest-point queries within a fixed radius over a set of points, by bucketing them in cubes
// of a quarter of the radius over their bounding box: a query looks in rings of cubes around its
// own, out to the radius, and stops once the rings seen lie farther than the nearest point found.
// FitToPoints asks tens of thousands of them per estimate: brute force over the few thousand
// points of a cloud was a third of its time, and cubes as big as the radius (27 scanned per
// query) still 30 %; these rings take the estimate of `refold bench check` from 82 to 72 ms.

#include <Eigen/Dense>
#include <cstdint>
#include <array>
#include <utility>
#include <vector>

#include "core/grid.h"

namespace refold::estimate {

class PointGrid {
 public:
  /// Indexes the rows of `points` (kept by reference: it must outlive the grid). `radius` (m,
  /// finite, > 0): how far a query looks.
  PointGrid(const Points& points, double radius);

  /// The row of `points` nearest to `p` within `radius` (inclusive; the first row on ties) and
  /// its squared distance; {-1, +inf} when none is that near. Within the radius the answer is
  /// the brute-force search's, bit for bit (the same float arithmetic in the same order).
  std::pair<int, float> Nearest(const Eigen::RowVector3f& p) const;

 private:
  /// The cell of `p`, each index clamped to [-1, dims]: a point off the grid looks only at the
  /// cells next to it.
  std::array<int, 3> Cell(const Eigen::RowVector3f& p) const;
  /// Compares the rows of cells (i, j, k0..k1), clipped to the grid, with the best so far.
  void ScanCells(const Eigen::RowVector3f& p, int i, int j, int k0, int k1, float* best,
                 int* arg) const;

  static constexpr int kFinestRings = 4;  ///< rings out to the radius on the finest grid

  const Points& points_;
  float radius2_;
  double cell_ = 1;
  int rings_ = 1;  // rings of cells out to the radius
  Eigen::RowVector3d origin_ = Eigen::RowVector3d::Zero();  // the lowest corner of the points
  std::array<int, 3> dims_ = {0, 0, 0};
  std::vector<int> starts_;  // per cell (x major, z minor), its first entry in rows_; one more
  std::vector<int> rows_;    // the rows of points_, by cell, ascending within each
};

/// The brute-force search PointGrid replaces: the nearest row of `among` to `p` (the first on
/// ties) and its squared distance, however far; {-1, +inf} for no rows.
std::pair<int, float> NearestByScan(const Eigen::RowVector3f& p, const Points& among);

}  // namespace refold::estimate
