#include "estimate/gaussian_mesh.h"

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/symmetry.h"

namespace refold::estimate {

void GaussianMesh::Check(const std::string& what) const {
  CheckGridMesh(mu, what + " mu");
  CheckGridMesh(sigma, what + " sigma");
  if (!(sigma.minCoeff() > 0.0f)) throw InputError(what + " sigma: variances must be > 0");
}

double GaussianNll(const Points& x, const GaussianMesh& e) {
  CheckGridMesh(x, "NLL target");
  double nll = 0.0;
  for (int r = 0; r < kVertices; ++r) {
    for (int c = 0; c < 3; ++c) {
      const double d = x(r, c) - e.mu(r, c), s = e.sigma(r, c);
      nll += 0.5 * (d * d / s + std::log(s));
    }
  }
  return nll;
}

double MinSymmetryNll(const Points& truth, const GaussianMesh& estimate, int* best_symmetry) {
  double best = std::numeric_limits<double>::infinity();
  int best_k = 0;
  for (int k = 0; k < kSymmetries; ++k) {
    const double nll = GaussianNll(ApplySymmetry(truth, k), estimate);
    if (nll < best) {
      best = nll;
      best_k = k;
    }
  }
  if (best_symmetry) *best_symmetry = best_k;
  return best;
}

}  // namespace refold::estimate
