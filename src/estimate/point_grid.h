#pragma once
// Nearest-point queries within a fixed radius over a set of points, by bucketing them in cubes
// at least as big as the radius over their bounding box (a query looks in its own cube and the
// 26 around it). FitToPoints asks
// tens of thousands of them per estimate; brute force over the few thousand points of a cloud
// was a third of its time.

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

  const Points& points_;
  float radius2_;
  double cell_ = 1;
  Eigen::RowVector3d origin_ = Eigen::RowVector3d::Zero();  // the lowest corner of the points
  std::array<int, 3> dims_ = {0, 0, 0};
  std::vector<int> starts_;  // per cell (x major, z minor), its first entry in rows_; one more
  std::vector<int> rows_;    // the rows of points_, by cell, ascending within each
};

/// The brute-force search PointGrid replaces: the nearest row of `among` to `p` (the first on
/// ties) and its squared distance, however far; {-1, +inf} for no rows.
std::pair<int, float> NearestByScan(const Eigen::RowVector3f& p, const Points& among);

}  // namespace refold::estimate
