#pragma once
// Spring topology of the grid (paper §IV-B): stretch springs to the 4 orthogonal neighbours,
// shear springs to the 4 diagonal neighbours and bend springs to the vertices two steps away
// along the grid axes, each undirected spring listed once.

#include <vector>

#include "core/grid.h"

namespace refold {

enum class SpringType { kStretch = 0, kShear = 1, kBend = 2 };

struct Spring {
  int a = 0;           ///< first vertex index
  int b = 0;           ///< second vertex index (b > a)
  float rest = 0.0f;   ///< rest length, in the units of the rest mesh
  SpringType type = SpringType::kStretch;
};

/// All springs of the grid, rest lengths taken from `rest_mesh` (by default the flat cloth, m).
/// Counts on 32x32: stretch 2*32*31 = 1984, shear 2*31*31 = 1922, bend 2*32*30 = 1920.
std::vector<Spring> GridSprings(const Points& rest_mesh = FlatCloth());

/// The order of one Gauss-Seidel sweep over `springs` (in list order, or backwards), regrouped
/// into waves: a spring's wave is one more than the latest wave of an earlier spring of the
/// sweep that shares a vertex with it. Springs of one wave touch disjoint vertices and any two
/// that share one keep their order, so a sweep in this order reads and writes what the list
/// order does: the same result to the bit. In list order each spring waits for the one before
/// (along a row they share a vertex); a wave's springs do not wait for each other, which took
/// the RGBD estimate's point fit (estimate/point_fit.h; `refold bench check`) from 64 to 43 ms.
std::vector<int> SweepOrder(const std::vector<Spring>& springs, bool forwards);

}  // namespace refold
