#pragma once
// Synthetic cloth shapes and estimates for the estimate tests and benchmark (no simulator needed).

#include <cmath>

#include "core/grid.h"
#include "core/normalize.h"
#include "core/rng.h"
#include "estimate/gaussian_mesh.h"

namespace refold::estimate::testing {

/// World meters to normalized units (scale only: the shapes are centred already).
inline Points Scaled(const Points& world) { return world * static_cast<float>(kNormScale); }

/// The flat cloth with the part x > x0 wrapped around a cylinder of radius r lying along y (an
/// isometric bend: no spring changes length beyond the chord effect). World meters.
inline Points BentCloth(double x0 = 0.02, double r = 0.03) {
  Points p = FlatCloth();
  for (int v = 0; v < kVertices; ++v) {
    const double x = p(v, 0);
    if (x > x0) {
      const double a = (x - x0) / r;
      p(v, 0) = static_cast<float>(x0 + r * std::sin(a));
      p(v, 2) = static_cast<float>(r * (1.0 - std::cos(a)));
    }
  }
  return p;
}

/// A half fold: the part x > x0 goes round a half cylinder of radius r and lies back on top at
/// z = 2 r (isometric, like BentCloth). World meters.
inline Points FoldedCloth(double x0 = 0.0, double r = 0.01) {
  Points p = FlatCloth();
  for (int v = 0; v < kVertices; ++v) {
    const double a = p(v, 0) - x0;
    if (a <= 0.0) continue;
    if (a < M_PI * r) {
      p(v, 0) = static_cast<float>(x0 + r * std::sin(a / r));
      p(v, 2) = static_cast<float>(r * (1.0 - std::cos(a / r)));
    } else {
      p(v, 0) = static_cast<float>(x0 - (a - M_PI * r));
      p(v, 2) = static_cast<float>(2.0 * r);
    }
  }
  return p;
}

/// The flat cloth with corner (0, 0) region lifted smoothly (no symmetry), world meters.
inline Points LiftedCorner(double height = 0.05) {
  Points p = FlatCloth();
  for (int v = 0; v < kVertices; ++v) {
    const double u = Geodesic(v).x(), w = Geodesic(v).y();
    const double d = std::hypot(u + 1.0, w + 1.0);  // distance from corner (-1, -1)
    if (d < 1.0) {
      const double lift = height * 0.5 * (1.0 + std::cos(M_PI * d));
      p(v, 2) = static_cast<float>(lift);
      // pull the lifted part inwards so edge lengths stay roughly the same
      const double shrink = 1.0 - 0.25 * lift / height;
      p(v, 0) = static_cast<float>(-0.12 + (p(v, 0) + 0.12) * shrink);
      p(v, 1) = static_cast<float>(-0.12 + (p(v, 1) + 0.12) * shrink);
    }
  }
  return p;
}

/// An estimate of `truth` (normalized): mu = truth + N(0, noise) per coordinate, variances
/// sigma_floor + U(0, sigma_spread).
inline GaussianMesh NoisyEstimate(const Points& truth, double noise, double sigma_floor,
                                  double sigma_spread, uint64_t seed) {
  Rng rng(seed);
  GaussianMesh e;
  e.mu = truth;
  e.sigma = Points::Constant(kVertices, 3, static_cast<float>(sigma_floor));
  for (int v = 0; v < kVertices; ++v) {
    for (int c = 0; c < 3; ++c) {
      e.mu(v, c) += static_cast<float>(rng.Normal(0.0, noise));
      e.sigma(v, c) += static_cast<float>(rng.Uniform(0.0, sigma_spread));
    }
  }
  return e;
}

}  // namespace refold::estimate::testing
