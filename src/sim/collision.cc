#include "sim/collision.h"

#include <algorithm>
#include <cmath>

namespace refold::sim {

void FindCollisionPairs(const Model& model, const float* x, const float* y, const float* z,
                        float radius, HashGrid* grid, CollisionPairs* pairs) {
  const int n = model.n;
  float lo[3] = {x[0], y[0], z[0]}, hi[3] = {x[0], y[0], z[0]};
  for (int i = 1; i < n; ++i) {
    lo[0] = std::min(lo[0], x[i]), hi[0] = std::max(hi[0], x[i]);
    lo[1] = std::min(lo[1], y[i]), hi[1] = std::max(hi[1], y[i]);
    lo[2] = std::min(lo[2], z[i]), hi[2] = std::max(hi[2], z[i]);
  }
  // cells of side >= radius, so touching vertices are in the same or adjacent cells; at most
  // 64 per axis (a cloth spread wider only gets coarser cells, still correct)
  const float inv = 1.0f / radius;
  int dim[3];
  float scale[3];
  for (int k = 0; k < 3; ++k) {
    // in double, so a spread too wide for an int (or not finite) gives 64 cells, not UB
    const double cells_k = (static_cast<double>(hi[k]) - lo[k]) * inv;
    dim[k] = cells_k >= 63.0 || !std::isfinite(cells_k) ? 64 : 1 + static_cast<int>(cells_k);
    scale[k] = dim[k] / std::max(hi[k] - lo[k], 1e-9f) * (1.0f - 1e-6f);
    scale[k] = std::min(scale[k], inv);
  }
  const int cells = dim[0] * dim[1] * dim[2];
  auto cell_of = [&](int i, int k) {
    const float p = k == 0 ? x[i] : k == 1 ? y[i] : z[i];
    const double ck = (static_cast<double>(p) - lo[k]) * scale[k];
    return ck >= dim[k] - 1 || !(ck >= 0) ? (ck > 0 ? dim[k] - 1 : 0) : static_cast<int>(ck);
  };
  // counting sort of the vertices by cell (x fastest); stable, so the order is deterministic
  grid->cell_start.assign(cells + 1, 0);
  grid->entries.resize(n);
  grid->cell.resize(n);
  grid->coords.resize(3 * n);
  for (int i = 0; i < n; ++i) {
    int* c = &grid->coords[3 * i];
    for (int k = 0; k < 3; ++k) c[k] = cell_of(i, k);
    grid->cell[i] = (c[2] * dim[1] + c[1]) * dim[0] + c[0];
    ++grid->cell_start[grid->cell[i] + 1];
  }
  for (int c = 0; c < cells; ++c) grid->cell_start[c + 1] += grid->cell_start[c];
  grid->fill.assign(grid->cell_start.begin(), grid->cell_start.end() - 1);
  for (int i = 0; i < n; ++i) grid->entries[grid->fill[grid->cell[i]]++] = i;

  pairs->a.clear();
  pairs->b.clear();
  pairs->target.clear();
  const float r2 = radius * radius;
  const float h = static_cast<float>(model.spacing);
  const float exclude2 = static_cast<float>(model.collision_exclude * model.collision_exclude);
  const float thickness = static_cast<float>(model.options.thickness);
  for (int i = 0; i < n; ++i) {
    const int* c = &grid->coords[3 * i];
    const int x0 = std::max(c[0] - 1, 0), x1 = std::min(c[0] + 1, dim[0] - 1);
    for (int cz = std::max(c[2] - 1, 0); cz <= std::min(c[2] + 1, dim[2] - 1); ++cz) {
      for (int cy = std::max(c[1] - 1, 0); cy <= std::min(c[1] + 1, dim[1] - 1); ++cy) {
        // the three cells along x are consecutive in the sorted entries: one range
        const int row = (cz * dim[1] + cy) * dim[0];
        for (int k = grid->cell_start[row + x0]; k < grid->cell_start[row + x1 + 1]; ++k) {
          const int j = grid->entries[k];
          if (j <= i) continue;
          float ex = x[i] - x[j], ey = y[i] - y[j], ez = z[i] - z[j];
          if (ex * ex + ey * ey + ez * ez >= r2) continue;
          // rest distance on the flat grid, from the grid indices
          float di = static_cast<float>(VertexRow(i) - VertexRow(j)) * h;
          float dj = static_cast<float>(VertexCol(i) - VertexCol(j)) * h;
          float rest2 = di * di + dj * dj;
          if (rest2 <= exclude2) continue;
          pairs->a.push_back(i);
          pairs->b.push_back(j);
          pairs->target.push_back(std::min(thickness, std::sqrt(rest2)));
        }
      }
    }
  }
}

}  // namespace refold::sim
