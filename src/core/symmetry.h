#pragma once
// The 8 symmetries of the square (the dihedral group D4) acting on the grid's labels.
// A mesh and its relabelings describe the same physical shape (paper Fig. 3).

#include <array>

#include "core/grid.h"

namespace refold {

constexpr int kSymmetries = 8;
using Permutation = std::array<int, kVertices>;

/// Symmetry k maps geodesic (u, v) to (sx*a, sy*b) where (a, b) = (v, u) if k & 4 else (u, v),
/// sx = -1 if k & 1, sy = -1 if k & 2. Symmetry 0 is the identity.
/// perm[p] is the vertex whose position becomes vertex p's under the relabeling.
const Permutation& Symmetry(int k);

/// out.row(p) = mesh.row(Symmetry(k)[p]).
Points ApplySymmetry(const Points& mesh, int k);

/// c with c[p] = b[a[p]]: relabeling by c equals relabeling by b, then by a.
Permutation Compose(const Permutation& a, const Permutation& b);

/// The inverse permutation.
Permutation Inverse(const Permutation& p);

/// The index k of a permutation among the 8 symmetries, or -1.
int SymmetryIndex(const Permutation& p);

}  // namespace refold
