// The textile tests of sim/textile.h: what they measure on clothes whose answer is known from
// physics (a clamp holds, a stiff plate stays flat, a limp one hangs), and what the bending
// models carry of a material's bending stiffness B (docs/materials.md, "Textile tests").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/test/expect_throws_message.h"
#include "sim/constraints.h"
#include "sim/run.h"
#include "sim/state.h"
#include "sim/step.h"
#include "sim/textile.h"

namespace refold::sim {
namespace {

SimOptions Isometric(int substeps = SimOptions{}.substeps) {
  SimOptions o;
  o.bending = BendingModel::kIsometric;
  o.substeps = substeps;
  return o;
}

TEST(Textile, PinnedVerticesDoNotMove) {
  Model m = BuildModel();
  for (int j = 0; j < kGrid; ++j) m.inv_mass[VertexIndex(0, j)] = 0.0f;
  Points start = FlatCloth();
  start.col(2).setConstant(0.5f);
  State s = StateFromMesh(m, start);
  const std::array<Eigen::Vector3d, 2> still = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (int f = 0; f < 50; ++f) StepFrame(m, &s, still);
  for (int j = 0; j < kGrid; ++j) {
    EXPECT_EQ(s.Position(VertexIndex(0, j)), start.row(VertexIndex(0, j)).cast<double>().transpose());
  }
  EXPECT_LT(s.z[VertexIndex(31, 0)], 0.5f - 0.1f);  // the rest hangs down
}

TEST(Textile, FlatClothStaysFlatUnderIsometricBending) {
  // the Laplacian of a flat (and of a rigidly moved) patch is zero: no force at rest
  Model m = BuildModel(Material{}, Isometric());
  Points flat = FlatCloth();
  State s = StateFromMesh(m, flat);
  const std::array<Eigen::Vector3d, 2> still = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (int f = 0; f < 50; ++f) StepFrame(m, &s, still);
  EXPECT_LT((s.Positions() - flat).rowwise().norm().maxCoeff(), 1e-4);
}

TEST(Textile, DrapeIsNearOneForAStiffPlateAndSmallForALimpCloth) {
  Material stiff, limp;
  stiff.bending_stiffness = 1e-2;  // bending length 22 cm: sticks out flat
  limp.bending_stiffness = 1e-8;   // 1.5 mm: hangs straight down
  // 40 substeps without over-relaxation: at 10 the sweeps cannot hold a plate this stiff
  // (0.40), and over-relaxed it keeps swaying
  SimOptions o = Isometric(40);
  o.bend_over_relaxation = 1.0;
  DrapeResult a = Drape(stiff, o), b = Drape(limp, o);
  EXPECT_GT(a.drape_coefficient, 0.9);
  EXPECT_LT(b.drape_coefficient, 0.35);
  EXPECT_LT(a.max_speed, 1e-3);
}

TEST(Textile, StretchGrowsWithTheLoad) {
  Material m;
  StretchResult none = HangingStrip(m, SimOptions{}, 0.0), loaded = HangingStrip(m, SimOptions{}, 0.1);
  EXPECT_GT(none.strain, 0.0);
  EXPECT_GT(loaded.strain, none.strain);
  EXPECT_GT(loaded.expected_strain, none.expected_strain);
  EXPECT_THROWS_MESSAGE(HangingStrip(m, SimOptions{}, std::nan("")), std::invalid_argument,
                        "load must be finite and >= 0 (N)");
}

// Isometric bending carries B at the default solver settings (10 substeps, 4 over-relaxed
// sweeps): the cantilever's bending length is within 15 % of (B / (density g))^(1/3) for every
// preset (ASTM D1388), in the presets' order.
TEST(Textile, IsometricBendingMeetsTheCantileverWithin15Percent) {
  double previous_measured = 0, previous_expected = 0;
  for (const char* name : {"default", "tshirt", "sweater", "swimsuit"}) {
    CantileverResult r = Cantilever(Material::Named(name), Isometric());
    EXPECT_NEAR(r.bending_length_m / r.expected_bending_length_m, 1.0, 0.15) << name;
    EXPECT_LT(r.max_speed, 1e-3) << name;
    ASSERT_GT(r.expected_bending_length_m, previous_expected) << name;
    EXPECT_GT(r.bending_length_m, previous_measured) << name;
    previous_measured = r.bending_length_m;
    previous_expected = r.expected_bending_length_m;
  }
}

// The swimsuit (the stiffest preset) after a diagonal fold, under isometric bending with the
// given yield curvature: the height of the folded cloth's highest vertex.
double DiagonalFoldHeight(double yield_curvature) {
  Material m = Material::Named("swimsuit");
  m.bending_yield_curvature = yield_curvature;
  Model model = BuildModel(m, Isometric());
  State s = StateFromMesh(model, FlatCloth());
  RunManipulation(model, manip::Manipulation::Parse("-1 -1 nan nan 1.4 1.4"), RunOptions{}, &s,
                  nullptr);
  return *std::max_element(s.z.begin(), s.z.end());
}

TEST(Textile, PlasticBendingKeepsAFoldThatAnElasticSheetSpringsOpen) {
  // two layers and a crease stand above one collision thickness (8 mm); flat is below 1 mm
  EXPECT_GT(DiagonalFoldHeight(Material{}.bending_yield_curvature), 0.008);
  EXPECT_LT(DiagonalFoldHeight(std::numeric_limits<double>::infinity()), 0.001);
}

TEST(Textile, AStateMadeFromAFoldedMeshTakesItsCreasesAsSet) {
  Model model = BuildModel(Material::Named("swimsuit"), Isometric());
  State s = StateFromMesh(model, FlatCloth());
  EXPECT_EQ(*std::max_element(s.bend_rest.begin(), s.bend_rest.end()), 0.0f);  // never creased
  RunManipulation(model, manip::Manipulation::Parse("-1 -1 nan nan 1.4 1.4"), RunOptions{}, &s,
                  nullptr);
  const Points folded = s.Positions();
  State again = StateFromMesh(model, folded);
  // every interior stencil is bent elastically by at most the yield, the rest is set
  const BendStencilSet& interior = model.bend_stencils[0];
  float most_set = 0;
  for (int c = 0; c < interior.size(); ++c) {
    const int* v = interior.v.data() + 5 * c;
    float n[3], l[3];
    if (!StencilNormal(again.x.data(), again.y.data(), again.z.data(), v, n)) continue;
    StencilLaplacian<5>(again.x.data(), again.y.data(), again.z.data(), v, l);
    const float bent = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
    EXPECT_LE(std::abs(bent - again.bend_rest[c]), interior.yield * 1.0001f) << c;
    most_set = std::max(most_set, std::abs(again.bend_rest[c]));
  }
  EXPECT_GT(most_set, interior.yield);  // the crease (bent to ~2.5 x the yield)
  const std::array<Eigen::Vector3d, 2> still = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (int f = 0; f < 40; ++f) StepFrame(model, &again, still);
  EXPECT_LT((again.Positions() - folded).rowwise().norm().mean(), 0.002);  // and it stays
}

TEST(Textile, SettleOptionsAreValidated) {
  SettleOptions bad;
  bad.frames = 0;
  EXPECT_THROWS_MESSAGE(Cantilever(Material{}, SimOptions{}, bad), std::invalid_argument,
                        "SettleOptions.frames must be in [1, 100000]");
}

}  // namespace
}  // namespace refold::sim
