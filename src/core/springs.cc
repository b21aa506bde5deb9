#include "core/springs.h"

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

}  // namespace refold
