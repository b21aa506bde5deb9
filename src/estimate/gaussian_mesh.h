#pragma once
// The VtM net's probabilistic mesh (paper §IV-A-1) and its Gaussian negative log-likelihood
// (paper eq. 2; docs/conventions.md): per vertex a diagonal 3D normal with means mu and
// variances sigma, NLL = sum over all 3 * 1024 coordinates of 1/2 [(x - mu)^2 / sigma + ln sigma]
// (the constant 1/2 ln 2 pi is left out). Everything here is in the normalized VtM frame.

#include "core/grid.h"

namespace refold::estimate {

/// Variance floor of the net's output activation ELU(a) + 1.05.
constexpr double kSigmaFloor = 0.05;

/// A probabilistic mesh estimate: per-vertex means and variances, 1024 x 3 each, normalized
/// units, labeled by the grid (row 32 i + j is vertex (i, j)).
struct GaussianMesh {
  Points mu;     ///< means
  Points sigma;  ///< variances (not standard deviations), > 0

  /// Throws InputError naming `what` unless both are finite 1024 x 3 and sigma > 0.
  void Check(const std::string& what) const;
};

/// sum 1/2 [(x - mu)^2 / sigma + ln sigma] over every coordinate of the 1024 vertices.
double GaussianNll(const Points& x, const GaussianMesh& estimate);

/// The paper's eq. 2: the minimum of GaussianNll over the 8 labelings of `truth`;
/// `best_symmetry`, when given, receives the minimizing labeling k (ApplySymmetry(truth, k)).
double MinSymmetryNll(const Points& truth, const GaussianMesh& estimate,
                      int* best_symmetry = nullptr);

}  // namespace refold::estimate
