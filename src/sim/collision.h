#pragma once
// Cloth-cloth collision candidates: a uniform grid over the cloth's bounding box (cells as wide
// as the search radius; Teschner et al. 2003 hash it, Ten Minute Physics' cloth self-collision
// too; a dense grid over the small bounding box needs no hash and has no bucket collisions)
// lists every vertex pair within a search radius. The list is built once per frame (and again
// only when a vertex has moved far enough to invalidate it; step.cc) and checked every substep.

#include <vector>

#include "sim/model.h"

namespace refold::sim {

/// Vertex pairs a < b that may touch, with the distance to keep between them.
struct CollisionPairs {
  std::vector<int> a, b;
  std::vector<float> target;  ///< min(thickness, rest distance), m
  int size() const { return static_cast<int>(a.size()); }
};

/// Reusable buffers of the grid (no state carries over between calls).
struct HashGrid {
  std::vector<int> cell_start;  ///< cells + 1 prefix sums
  std::vector<int> entries;     ///< vertex indices sorted by cell
  std::vector<int> cell;        ///< cell of each vertex
  std::vector<int> coords;      ///< its cell's x, y, z indices, 3 per vertex
  std::vector<int> fill;        ///< next free entry of each cell while sorting
};

/// All pairs closer than `radius` whose rest distance exceeds model.collision_exclude, in a
/// deterministic order (by a, then by cell scan). Positions are SoA arrays of model.n.
void FindCollisionPairs(const Model& model, const float* x, const float* y, const float* z,
                        float radius, HashGrid* grid, CollisionPairs* pairs);

}  // namespace refold::sim
