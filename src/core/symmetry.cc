#include "core/symmetry.h"

#include "core/error.h"

namespace refold {

const Permutation& Symmetry(int k) {
  static const std::array<Permutation, kSymmetries> table = [] {
    std::array<Permutation, kSymmetries> t{};
    for (int s = 0; s < kSymmetries; ++s) {
      for (int i = 0; i < kGrid; ++i) {
        for (int j = 0; j < kGrid; ++j) {
          int a = i, b = j;
          if (s & 4) std::swap(a, b);
          if (s & 1) a = kGrid - 1 - a;
          if (s & 2) b = kGrid - 1 - b;
          t[s][VertexIndex(i, j)] = VertexIndex(a, b);
        }
      }
    }
    return t;
  }();
  if (k < 0 || k >= kSymmetries) throw std::invalid_argument("symmetry index must be in [0, 8)");
  return table[k];
}

Points ApplySymmetry(const Points& mesh, int k) {
  const Permutation& perm = Symmetry(k);
  Points out(mesh.rows(), 3);
  for (int p = 0; p < kVertices; ++p) out.row(p) = mesh.row(perm[p]);
  return out;
}

Permutation Compose(const Permutation& a, const Permutation& b) {
  Permutation c{};
  for (int p = 0; p < kVertices; ++p) c[p] = b[a[p]];
  return c;
}

Permutation Inverse(const Permutation& p) {
  Permutation inv{};
  for (int q = 0; q < kVertices; ++q) inv[p[q]] = q;
  return inv;
}

int SymmetryIndex(const Permutation& p) {
  for (int k = 0; k < kSymmetries; ++k) {
    if (Symmetry(k) == p) return k;
  }
  return -1;
}

}  // namespace refold
