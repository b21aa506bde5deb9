// The constraint projections of sim/constraints.h on hand-made configurations: the bending
// projection against the residual it is meant to remove.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"
#include "sim/constraints.h"

namespace refold::sim {
namespace {

// Isometric bending is linear in the positions: one unrelaxed step of a rigid stencil (no
// compliance) lands on C = 0.
template <int kPoints>
void ExpectOneStepZeroesTheResidual() {
  Rng rng(11, kPoints);
  std::vector<Packed> p(kPoints);
  std::vector<float> x(kPoints), y(kPoints), z(kPoints), w(kPoints);
  std::vector<int> v(kPoints);
  for (int k = 0; k < kPoints; ++k) {
    v[k] = k;
    p[k] = Packed{float(rng.Uniform(-0.01, 0.01)), float(rng.Uniform(-0.01, 0.01)),
                  float(rng.Uniform(0.0, 0.01)), 0.0f};
    w[k] = float(rng.Uniform(1e3, 4e4));
  }
  float before[3], after[3];
  auto residual = [&](float* c) {
    for (int k = 0; k < kPoints; ++k) x[k] = p[k][0], y[k] = p[k][1], z[k] = p[k][2];
    BendResidual<kPoints>(x.data(), y.data(), z.data(), v.data(), 0.0f, c);
  };
  residual(before);
  Packed lambda{};
  ProjectBendStencil<kPoints>(p.data(), v.data(), w.data(), 0.0f,
                              -1.0f / BendDenominator<kPoints>(v.data(), w.data(), 0.0f), 0.0f,
                              lambda);
  residual(after);
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(after[d], 0.0f, 1e-5f * std::abs(before[d]) + 1e-9f);
  EXPECT_GT(std::abs(before[0]) + std::abs(before[1]) + std::abs(before[2]), 1e-4f);
}

TEST(Constraints, OneRigidBendStepZeroesTheResidual) {
  ExpectOneStepZeroesTheResidual<5>();
  ExpectOneStepZeroesTheResidual<3>();
}

}  // namespace
}  // namespace refold::sim
