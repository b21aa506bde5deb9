#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/test/expect_throws_message.h"
#include "sim/model.h"
#include "sim/state.h"

namespace refold::sim {
namespace {

TEST(Material, NamedPresetsHaveArcsimDensities) {
  EXPECT_DOUBLE_EQ(Material::Named("tshirt").density, 0.187);
  EXPECT_DOUBLE_EQ(Material::Named("sweater").density, 0.224);
  EXPECT_DOUBLE_EQ(Material::Named("swimsuit").density, 0.204);
  // relative stiffness from ARCSim: the swimsuit stretches most and bends least easily
  Material t = Material::Named("tshirt"), w = Material::Named("swimsuit");
  EXPECT_GT(w.stretch_compliance, t.stretch_compliance);
  EXPECT_GT(w.bending_stiffness, t.bending_stiffness);
  EXPECT_DOUBLE_EQ(t.table_friction, 0.3);
  EXPECT_DOUBLE_EQ(t.cloth_friction, 0.6);
}

TEST(Material, InClassDefaultsAreTheDefaultPreset) {
  Material d = Material::Named("default"), m;
  EXPECT_NEAR(m.density, d.density, 1e-12);
  EXPECT_NEAR(m.stretch_compliance, d.stretch_compliance, 0.01 * d.stretch_compliance);
  EXPECT_NEAR(m.shear_compliance, d.shear_compliance, 0.01 * d.shear_compliance);
  EXPECT_DOUBLE_EQ(m.bending_stiffness, d.bending_stiffness);
}

TEST(Material, UnknownNameListsKnownNames) {
  try {
    Material::Named("silk");
    FAIL();
  } catch (const InputError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("silk"), std::string::npos);
    EXPECT_NE(what.find("swimsuit"), std::string::npos);
  }
}

TEST(SimOptions, ValidateNamesTheField) {
  SimOptions o;
  o.table_friction = -0.1;
  try {
    o.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("table_friction"), std::string::npos);
  }
  o = SimOptions{};
  o.substeps = 0;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "SimOptions.substeps must be in [1, 1000]");
  EXPECT_NO_THROW(SimOptions{}.Validate());
}

TEST(Model, MassAndConstraintCounts) {
  SimOptions o;
  o.bending = BendingModel::kSprings;  // stretch, shear and bend springs
  Model m = BuildModel(Material{}, o);
  EXPECT_NEAR(m.TotalMass(), 0.30 * 0.24 * 0.24, 1e-6);
  ASSERT_EQ(m.constraints.size(), 3u);
  EXPECT_EQ(m.constraints[0].size(), 1984);
  EXPECT_EQ(m.constraints[1].size(), 1922);
  EXPECT_EQ(m.constraints[2].size(), 1920);
  // an interior vertex carries 6 triangles' thirds: one cell's area
  double cell = (0.24 / 31) * (0.24 / 31);
  EXPECT_NEAR(m.mass[VertexIndex(10, 10)], 0.30 * cell, 1e-9);
  EXPECT_NEAR(m.dt, 0.04 / m.options.substeps, 1e-15);
}

TEST(Model, IsometricBendingReplacesTheBendSprings) {
  SimOptions o;
  o.bending = BendingModel::kIsometric;
  Model m = BuildModel(Material{}, o);
  ASSERT_EQ(m.constraints.size(), 2u);  // stretch and shear only
  ASSERT_EQ(m.bend_stencils.size(), 2u);
  EXPECT_EQ(m.bend_stencils[0].size(), 30 * 30);  // interior vertices
  EXPECT_EQ(m.bend_stencils[1].size(), 4 * 30);   // edge vertices but the corners
  // compliance = vertex area / B: h^2 / B inside, half of it on an edge
  const double h2 = (0.24 / 31) * (0.24 / 31);
  EXPECT_NEAR(m.bend_stencils[0].compliance, h2 / 30e-6, 1e-6 * h2 / 30e-6);
  EXPECT_NEAR(m.bend_stencils[1].compliance, h2 / 2 / 30e-6, 1e-6 * h2 / 30e-6);
  // each stencil is a vertex and its grid neighbours
  const BendStencilSet& in = m.bend_stencils[0];
  const int c = VertexRow(in.v[0]), d = VertexCol(in.v[0]);
  EXPECT_EQ(in.v[1], VertexIndex(c - 1, d));
  EXPECT_EQ(in.v[4], VertexIndex(c, d + 1));
  EXPECT_EQ(BendingModelName(ParseBendingModel("isometric")), "isometric");
  EXPECT_THROWS_MESSAGE(ParseBendingModel("plate"), InputError,
                        "unknown bending model 'plate' (known: isometric, springs)");
}

// Splits a list of constraints (`points` vertices each) into the fewest runs in which no two
// share a vertex, walking it in order: the batches a sweep can take without waiting on writes.
int ConflictFreeRuns(const std::vector<int>& v, int points) {
  int runs = v.empty() ? 0 : 1;
  std::vector<char> used(kVertices, 0);
  for (size_t c = 0; c < v.size(); c += points) {
    bool clash = false;
    for (int k = 0; k < points; ++k) clash |= used[v[c + k]] != 0;
    if (clash) {
      ++runs;
      std::fill(used.begin(), used.end(), 0);
    }
    for (int k = 0; k < points; ++k) used[v[c + k]] = 1;
  }
  return runs;
}

TEST(Model, BendStencilsComeInBatchesThatShareNoVertex) {
  SimOptions o;
  o.bending = BendingModel::kIsometric;
  Model m = BuildModel(Material{}, o);
  // every interior vertex centres one 5-point stencil, every edge vertex but the corners one
  // 3-point stencil
  std::vector<int> centred(kVertices, 0);
  for (const BendStencilSet& set : m.bend_stencils) {
    for (int c = 0; c < set.size(); ++c) ++centred[set.v[set.points * c]];
  }
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      const bool corner = (i == 0 || i == kGrid - 1) && (j == 0 || j == kGrid - 1);
      EXPECT_EQ(centred[VertexIndex(i, j)], corner ? 0 : 1) << i << " " << j;
    }
  }
  EXPECT_EQ(ConflictFreeRuns(m.bend_stencils[0].v, 5), 5);   // five colours
  EXPECT_LE(ConflictFreeRuns(m.bend_stencils[1].v, 3), 12);  // three per edge at most
}

TEST(Model, FrictionOverridesTheMaterial) {
  SimOptions o;
  o.table_friction = 0.0;
  Model m = BuildModel(Material::Named("default"), o);
  EXPECT_EQ(m.table_mu_k, 0.0);
  EXPECT_DOUBLE_EQ(m.cloth_mu_k, 0.6);
}

TEST(State, GraspHoldsAndReleaseClears) {
  Model m = BuildModel();
  State s = StateFromMesh(m, FlatCloth());
  Grasp(m, &s, 0, 5);
  EXPECT_EQ(s.grasped[0], 5);
  EXPECT_FLOAT_EQ(s.hands[0].x(), FlatCloth()(5, 0));
  EXPECT_THROWS_MESSAGE(Grasp(m, &s, 1, 5), std::invalid_argument,
                        "Grasp: vertex 5 is already held by the other hand");
  EXPECT_THROWS_MESSAGE(Grasp(m, &s, 2, 6), std::invalid_argument,
                        "Grasp: hand must be 0 or 1, got 2");
  EXPECT_THROWS_MESSAGE(Grasp(m, &s, 1, 1024), std::invalid_argument,
                        "Grasp: vertex must be in [0, 1024), got 1024");
  Release(&s, 0);
  EXPECT_EQ(s.grasped[0], -1);
  EXPECT_TRUE(std::isnan(s.hands[0].x()));
}

TEST(State, FromMeshRejectsWrongSize) {
  Model m = BuildModel();
  Points p(10, 3);
  p.setZero();
  EXPECT_THROWS_MESSAGE(StateFromMesh(m, p), InputError,
                        "expected a 32x32 grid mesh (1024 vertices), got 10 vertices");
}

}  // namespace
}  // namespace refold::sim
