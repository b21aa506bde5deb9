#include "core/springs.h"

#include <algorithm>
#include <stdexcept>

namespace refold {

std::vector<Spring> GridSprings(const Points& rest_mesh) {
  CheckGridMesh(rest_mesh, "spring rest mesh");
  std::vector<Spring> springs;
  auto add = [&](int i0, int j0, int i1, int j1, SpringType type) {
    if (i1 < 0 || i1 >= kGrid || j1 < 0 || j1 >= kGrid) return;
    int a = VertexIndex(i0, j0), b = VertexIndex(i1, j1);
    if (a > b) std::swap(a, b);
    springs.push_back({a, b, (rest_mesh.row(a) - rest_mesh.row(b)).norm(), type});
  };
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      add(i, j, i + 1, j, SpringType::kStretch);
      add(i, j, i, j + 1, SpringType::kStretch);
      add(i, j, i + 1, j + 1, SpringType::kShear);
      add(i, j, i + 1, j - 1, SpringType::kShear);
      add(i, j, i + 2, j, SpringType::kBend);
      add(i, j, i, j + 2, SpringType::kBend);
    }
  }
  return springs;
}

std::vector<int> SweepOrder(const std::vector<Spring>& springs, bool forwards) {
  const int n = static_cast<int>(springs.size());
  std::vector<int> wave(n), last(kVertices, 0), count;
  for (int k = 0; k < n; ++k) {
    const Spring& sp = springs[forwards ? k : n - 1 - k];
    if (sp.a < 0 || sp.a >= kVertices || sp.b < 0 || sp.b >= kVertices) {
      throw std::invalid_argument("SweepOrder: a spring's vertex is not in the grid");
    }
    const int w = std::max(last[sp.a], last[sp.b]);
    wave[k] = w;
    last[sp.a] = last[sp.b] = w + 1;
    if (w >= static_cast<int>(count.size())) count.resize(w + 1, 0);
    ++count[w];
  }
  // counting sort by wave, the sweep's order kept within each
  std::vector<int> start(count.size() + 1, 0), order(n);
  for (size_t w = 0; w < count.size(); ++w) start[w + 1] = start[w] + count[w];
  for (int k = 0; k < n; ++k) order[start[wave[k]]++] = forwards ? k : n - 1 - k;
  return order;
}

}  // namespace refold
