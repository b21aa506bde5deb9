// Physics of the default material, with numbers, under each bending model (SimOptions::bending).
// Expected values come from the physics (rest lengths, geometry of the fold, the table's
// motion), never from the simulator.

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <cmath>

#include "core/error.h"
#include "core/grid.h"
#include "sim/constraints.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold::sim {
namespace {

const std::array<Eigen::Vector3d, 2> kStill = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};

SimOptions WithBending(BendingModel bending) {
  SimOptions o;
  o.bending = bending;
  return o;
}

class Physics : public ::testing::TestWithParam<BendingModel> {
 protected:
  Model DefaultModel() const { return BuildModel(Material{}, WithBending(GetParam())); }
};

double MinZ(const State& s) { return *std::min_element(s.z.begin(), s.z.end()); }
double MaxZ(const State& s) { return *std::max_element(s.z.begin(), s.z.end()); }

// Kinetic + gravitational energy, from first principles, plus the isometric bending's elastic
// energy |L - rest n|^2 / (2 compliance) per stencil (sim/model.h): with a compliance that
// matters, a bent cloth that straightens turns it into motion. The springs' term is left out:
// the cloth is nearly inextensible, and what is left of C after one sweep per substep is solver
// residual, not stored elastic energy (0.3 N/m pulls the stiff springs by 0.03 %).
double Energy(const Model& m, const State& s) {
  double e = 0;
  for (int i = 0; i < m.n; ++i) {
    double v2 = double(s.vx[i]) * s.vx[i] + double(s.vy[i]) * s.vy[i] + double(s.vz[i]) * s.vz[i];
    e += m.mass[i] * (0.5 * v2 + 9.81 * s.z[i]);
  }
  for (size_t k = 0; k < m.bend_stencils.size(); ++k) {
    const BendStencilSet& set = m.bend_stencils[k];
    for (int c = 0; c < set.size(); ++c) {
      const int* v = set.v.data() + set.points * c;
      float l[3];
      if (set.points == 5) {
        const float rest = (k == 0 && !s.bend_rest.empty()) ? s.bend_rest[c] : 0.0f;
        BendResidual<5>(s.x.data(), s.y.data(), s.z.data(), v, rest, l);
      } else {
        BendResidual<3>(s.x.data(), s.y.data(), s.z.data(), v, 0.0f, l);
      }
      e += (double(l[0]) * l[0] + double(l[1]) * l[1] + double(l[2]) * l[2]) / (2 * set.compliance);
    }
  }
  return e;
}

TEST_P(Physics, FlatClothAtRestStaysWithinATenthOfAMillimetre) {
  Model m = DefaultModel();
  Points flat = FlatCloth();
  State s = StateFromMesh(m, flat);
  for (int f = 0; f < 100; ++f) StepFrame(m, &s, kStill);
  double worst = (s.Positions() - flat).rowwise().norm().maxCoeff();
  EXPECT_LT(worst, 1e-4);
}

TEST_P(Physics, DroppedClothSettlesFlatAboveTheTable) {
  Model m = DefaultModel();
  Points start = FlatCloth();
  start.col(2).array() += 0.05f;
  State s = StateFromMesh(m, start);
  double lowest = 1;
  for (int f = 0; f < 60; ++f) {
    StepFrame(m, &s, kStill);
    lowest = std::min(lowest, MinZ(s));
  }
  EXPECT_GE(lowest, 0.0);     // never below the table
  EXPECT_LT(MaxZ(s), 1e-3);   // flat on it
  Points p = s.Positions();
  EXPECT_NEAR(p.col(0).maxCoeff() - p.col(0).minCoeff(), 0.24, 2e-3);
  EXPECT_NEAR(p.col(1).maxCoeff() - p.col(1).minCoeff(), 0.24, 2e-3);
}

// Lifts the cloth by two adjacent corners, held at their rest distance, 0.3 m above the table
// (above its side) in 30 frames, lets it settle for 150; returns the largest stretch strain.
double HangingStrain(const Model& m) {
  State s = StateFromMesh(m, FlatCloth());
  Grasp(m, &s, 0, VertexIndex(0, 0));
  Grasp(m, &s, 1, VertexIndex(0, 31));
  std::array<Eigen::Vector3d, 2> lift = {Eigen::Vector3d(0, 0, 0.01), Eigen::Vector3d(0, 0, 0.01)};
  for (int f = 0; f < 30; ++f) StepFrame(m, &s, lift);
  for (int f = 0; f < 150; ++f) StepFrame(m, &s, kStill);
  EXPECT_GT(MinZ(s), 0.01);  // hangs free of the table
  EXPECT_NEAR(GripperStrain(m, s), 0.0, 1e-5);
  return MaxStretchStrain(m, s);
}

TEST_P(Physics, ClothHangingFromTwoCornersStretchesUnderThreePercent) {
  EXPECT_LT(HangingStrain(DefaultModel()), 0.03);
}

// The table moves 8 cm along x at 5 cm/s; returns the cloth's mean x displacement.
double ClothShiftOnMovingTable(double friction, BendingModel bending) {
  SimOptions o = WithBending(bending);
  o.table_friction = friction;
  Model m = BuildModel(Material::Named("default"), o);
  State s = StateFromMesh(m, FlatCloth());
  for (int f = 0; f < 40; ++f) StepFrame(m, &s, kStill, Eigen::Vector2d(0.002, 0));
  EXPECT_NEAR(s.table.x(), 0.08, 1e-9);
  double mean = 0;
  for (float x : s.x) mean += x;
  return mean / m.n - 0.0;
}

TEST_P(Physics, TableDragsTheClothWithHighFriction) {
  EXPECT_NEAR(ClothShiftOnMovingTable(1.0, GetParam()), 0.08, 0.005);
}

TEST_P(Physics, ClothStaysPutOnAFrictionlessMovingTable) {
  EXPECT_NEAR(ClothShiftOnMovingTable(0.0, GetParam()), 0.0, 0.005);
}

// The half fold -1 -1 -1 1 1.4 0 from the flat cloth: the grasped corners (0, 0) and (0, 31) are
// folded onto (31, 0) and (31, 31). Checks the corner distance and the folded size against the
// given tolerances, and that the layers stay apart.
void CheckHalfFold(const Model& m, double corner_tolerance, double size_tolerance,
                   const RunOptions& options) {
  State s = StateFromMesh(m, FlatCloth());
  const manip::Manipulation fold = manip::Manipulation::Parse("-1 -1 -1 1 1.4 0");
  RunResult r = RunManipulation(m, fold, options, &s, nullptr);
  EXPECT_FALSE(r.overstretched);
  Points p = s.Positions();
  EXPECT_LT((p.row(VertexIndex(0, 0)) - p.row(VertexIndex(31, 0))).norm(), corner_tolerance);
  EXPECT_LT((p.row(VertexIndex(0, 31)) - p.row(VertexIndex(31, 31))).norm(), corner_tolerance);
  // folded in half: 0.12 x 0.24 m
  EXPECT_NEAR(p.col(0).maxCoeff() - p.col(0).minCoeff(), 0.12, size_tolerance);
  EXPECT_NEAR(p.col(1).maxCoeff() - p.col(1).minCoeff(), 0.24, size_tolerance);
  EXPECT_GE(p.col(2).minCoeff(), 0.0f);
  EXPECT_LT(p.col(2).maxCoeff(), 0.03f);  // lies flat-ish: two layers and a crease
  // layers stay apart: vertices not joined by a spring are at least half a thickness apart
  double closest = 1;
  for (int a = 0; a < m.n; ++a) {
    for (int b = a + 1; b < m.n; ++b) {
      int di = std::abs(VertexRow(a) - VertexRow(b)), dj = std::abs(VertexCol(a) - VertexCol(b));
      bool spring = (di + dj == 1) || (di == 1 && dj == 1) || (di + dj == 2 && di * dj == 0);
      if (!spring) closest = std::min(closest, double((p.row(a) - p.row(b)).norm()));
    }
  }
  EXPECT_GT(closest, 0.5 * m.options.thickness);
}

// The fold's accuracy targets on the default arc (docs/conventions.md: 0.8 of the paper's height).
TEST_P(Physics, HalfFoldLaysTheCornersOnTheOppositeCorners) { CheckHalfFold(DefaultModel(), 0.02, 0.01, {}); }

// The paper's own arc is longer than the 12 cm flap: it lifts the crease and carries it forward,
// and the corners land 4.2 cm off (docs/simulator.md, "Half fold and the arc"). A regression
// bound at 4.5 cm, not a target.
TEST_P(Physics, HalfFoldOnThePapersArcLandsTheCornersWithinFourAndAHalfCentimetres) {
  RunOptions paper;
  paper.arc.height_scale = 1.0;
  CheckHalfFold(DefaultModel(), 0.045, 0.02, paper);
}

TEST_P(Physics, EnergyNeverGrowsDuringAFreeSettle) {
  Model m = DefaultModel();
  // a simulated start: one corner lifted 0.1 m and carried 5 cm sideways, then let go
  State s = StateFromMesh(m, FlatCloth());
  Grasp(m, &s, 0, VertexIndex(0, 0));
  std::array<Eigen::Vector3d, 2> lift = {Eigen::Vector3d(0.0025, 0, 0.005), Eigen::Vector3d::Zero()};
  for (int f = 0; f < 20; ++f) StepFrame(m, &s, lift);
  Release(&s, 0);
  double previous = Energy(m, s), first = previous;
  for (int f = 0; f < 80; ++f) {
    StepFrame(m, &s, kStill);
    double e = Energy(m, s);
    // once landed, a standing wrinkle (kinetic energy ~1e-7 J) jitters as contacts and bending
    // settle it: up to 0.23 % (springs) and 0.18 % (isometric) of the start in some frames.
    // Allow 0.3 % of the start energy per frame (docs/simulator.md, weak points)
    EXPECT_LE(e, previous + 3e-3 * first) << "frame " << f;
    previous = e;
  }
  EXPECT_LT(previous, 0.5 * first);
}

TEST_P(Physics, DivergenceIsAComputeError) {
  Model m = DefaultModel();
  State s = StateFromMesh(m, FlatCloth());
  s.vz[100] = 1e6f;  // an exploded state
  EXPECT_THROWS_MESSAGE(StepFrame(m, &s, kStill), ComputeError,
                        "simulation diverged at frame 1: vertex 0 moves at");
  State t = StateFromMesh(m, FlatCloth());
  t.x[3] = std::nanf("");
  EXPECT_FALSE(DivergenceReason(m, t).empty());
}

// The largest strain of any stretch edge (grid neighbours) over the sequence's frames.
double MaxEdgeStrain(const Model& m, const Sequence& seq) {
  double worst = 0;
  for (int f = 0; f < seq.frames(); ++f) {
    const Points p = seq.Frame(f);
    for (int i = 0; i < kGrid; ++i) {
      for (int j = 0; j < kGrid; ++j) {
        const int v = VertexIndex(i, j);
        if (i + 1 < kGrid) worst = std::max<double>(worst, (p.row(v) - p.row(VertexIndex(i + 1, j))).norm());
        if (j + 1 < kGrid) worst = std::max<double>(worst, (p.row(v) - p.row(VertexIndex(i, j + 1))).norm());
      }
    }
  }
  return worst / m.spacing - 1;
}

// A two-hand drag of 1.8 cloth sides that crumples the cloth on itself: the sweeps and the
// contacts leave single edges past twice their rest length; strain limiting after the contacts
// holds every frame's worst edge to a fraction of that (docs/simulator.md, "Strain limiting").
TEST(StrainLimit, BoundsTheEdgesACrumplingDragOverstretches) {
  const manip::Manipulation drag = manip::Manipulation::Parse("1 1 1 -1 0.123286 1.82229");
  double strain[2];
  for (int limited = 0; limited < 2; ++limited) {
    SimOptions o;
    o.strain_limit = limited ? 0.1 : 0.0;
    const Model m = BuildModel(Material{}, o);
    State s = StateFromMesh(m, FlatCloth());
    Sequence seq;
    RunManipulation(m, drag, {}, &s, &seq);
    strain[limited] = MaxEdgeStrain(m, seq);
  }
  EXPECT_GT(strain[0], 1.0);  // measured 1.09
  EXPECT_LT(strain[1], 0.45);  // measured 0.40: one sweep per substep, the table after it
  SimOptions bad;
  bad.strain_limit = -0.1;
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument, "strain_limit");
}

INSTANTIATE_TEST_SUITE_P(Bending, Physics,
                         ::testing::Values(BendingModel::kSprings, BendingModel::kIsometric),
                         [](const auto& info) { return BendingModelName(info.param); });

}  // namespace
}  // namespace refold::sim
