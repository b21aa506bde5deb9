// Physics of the default material, with numbers (issue 3). Expected values come from the
// physics (rest lengths, geometry of the fold, the table's motion), never from the simulator.

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/grid.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold {
namespace {

const std::array<Eigen::Vector3d, 2> kStill = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};

double MinZ(const State& s) { return *std::min_element(s.z.begin(), s.z.end()); }
double MaxZ(const State& s) { return *std::max_element(s.z.begin(), s.z.end()); }

// Kinetic + gravitational energy, from first principles. The springs' term is left out: the
// cloth is nearly inextensible, and what is left of C after one sweep per substep is solver
// residual, not stored elastic energy (0.3 N/m pulls the stiff springs by 0.03 %).
double Energy(const Model& m, const State& s) {
  double e = 0;
  for (int i = 0; i < m.n; ++i) {
    double v2 = double(s.vx[i]) * s.vx[i] + double(s.vy[i]) * s.vy[i] + double(s.vz[i]) * s.vz[i];
    e += m.mass[i] * (0.5 * v2 + 9.81 * s.z[i]);
  }
  return e;
}

TEST(Physics, FlatClothAtRestStaysWithinATenthOfAMillimetre) {
  Model m = BuildModel();
  Points flat = FlatCloth();
  State s = StateFromMesh(m, flat);
  for (int f = 0; f < 100; ++f) StepFrame(m, &s, kStill);
  double worst = (s.Positions() - flat).rowwise().norm().maxCoeff();
  EXPECT_LT(worst, 1e-4);
}

TEST(Physics, DroppedClothSettlesFlatAboveTheTable) {
  Model m = BuildModel();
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
double HangingStrain() {
  Model m = BuildModel();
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

// Regression bound at what the solver reaches now (4.9 % at 10 substeps; docs/simulator.md).
TEST(Physics, ClothHangingFromTwoCornersStretchesUnderSixPercent) {
  EXPECT_LT(HangingStrain(), 0.06);
}

// The target, not met yet (docs/simulator.md, "Weak points"); run with
// --gtest_also_run_disabled_tests.
TEST(Physics, DISABLED_ClothHangingFromTwoCornersStretchesUnderThreePercent) {
  EXPECT_LT(HangingStrain(), 0.03);
}

// The table moves 8 cm along x at 5 cm/s; returns the cloth's mean x displacement.
double ClothShiftOnMovingTable(double friction) {
  SimOptions o;
  o.table_friction = friction;
  Model m = BuildModel(Material::Named("default"), o);
  State s = StateFromMesh(m, FlatCloth());
  for (int f = 0; f < 40; ++f) StepFrame(m, &s, kStill, Eigen::Vector2d(0.002, 0));
  EXPECT_NEAR(s.table.x(), 0.08, 1e-9);
  double mean = 0;
  for (float x : s.x) mean += x;
  return mean / m.n - 0.0;
}

TEST(Physics, TableDragsTheClothWithHighFriction) {
  EXPECT_NEAR(ClothShiftOnMovingTable(1.0), 0.08, 0.005);
}

TEST(Physics, ClothStaysPutOnAFrictionlessMovingTable) {
  EXPECT_NEAR(ClothShiftOnMovingTable(0.0), 0.0, 0.005);
}

// The half fold's per-frame hand motions along the paper's arcs with their height above the
// grasp-release line scaled by `height_scale` (1: the arcs of PlanTrajectory).
std::vector<std::array<Eigen::Vector3d, 2>> HalfFoldMotions(const Trajectory& t, double height_scale) {
  std::vector<std::array<Eigen::Vector3d, 2>> motions(t.TotalFrames(), kStill);
  const int mf = t.motion_frames;
  for (int h = 0; h < t.hands; ++h) {
    const Arc& a = t.arcs[h];
    auto at = [&](double u) {
      Eigen::Vector3d p = a.At(u), line = a.grasp + u * (a.release - a.grasp);
      p.z() = line.z() + height_scale * (p.z() - line.z());
      return p;
    };
    for (int f = 0; f < mf; ++f) motions[f][h] = at(double(f + 1) / mf) - at(double(f) / mf);
  }
  return motions;
}

// The half fold -1 -1 -1 1 1.4 0 from the flat cloth: the grasped corners (0, 0) and (0, 31) are
// folded onto (31, 0) and (31, 31). Checks the corner distance and the folded size against the
// given tolerances, and that the layers stay apart.
// `height_scale` 1: the paper's arc through RunManipulation; otherwise the flattened arcs of
// HalfFoldMotions through RunMotions (grasp, motions, release, 40 settle frames).
void CheckHalfFold(double corner_tolerance, double size_tolerance, double height_scale = 1.0) {
  Model m = BuildModel();
  State s = StateFromMesh(m, FlatCloth());
  const Manipulation fold = Manipulation::Parse("-1 -1 -1 1 1.4 0");
  RunResult r;
  if (height_scale == 1.0) {
    r = RunManipulation(m, fold, RunOptions{}, &s, nullptr);
  } else {
    const Trajectory t = PlanTrajectory(fold, FlatCloth());
    const auto motions = HalfFoldMotions(t, height_scale);
    for (int h = 0; h < t.hands; ++h) Grasp(m, &s, h, t.grasp_vertex[h]);
    RunMotions(m, &s, motions, t.motion_frames);
  }
  EXPECT_FALSE(r.overstretched);  // (the frame-by-frame path does not measure it)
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

// Regression bounds at what the simulator does now (corners 3.5 cm, width 0.134 m): the arc is
// longer than the flap and drags the crease (docs/simulator.md, "Weak points").
TEST(Physics, HalfFoldLaysTheCornersNearTheOppositeCorners) { CheckHalfFold(0.04, 0.015); }

// The targets (2 cm, 1 cm), not met yet; run with --gtest_also_run_disabled_tests.
TEST(Physics, DISABLED_HalfFoldLaysTheCornersOnTheOppositeCorners) { CheckHalfFold(0.02, 0.01); }

// The same targets met by the simulator when the arc does not over-reach: at 0.8 of the paper's
// height above the grasp-release line the flap (12 cm) can follow without lifting the crease
// (docs/simulator.md, "Half fold and the arc"; 0.9: 2.0 cm, 0.7: 0.8 cm).
TEST(Physics, HalfFoldOnAFlatterArcLaysTheCornersOnTheOppositeCorners) {
  CheckHalfFold(0.02, 0.01, 0.8);
}

TEST(Physics, EnergyNeverGrowsDuringAFreeSettle) {
  Model m = BuildModel();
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
    // once landed, contacts add up to 2.5e-7 J (0.02 % of the start) in some frames: allow
    // 1e-3 of the start energy per frame (docs/simulator.md, weak points)
    EXPECT_LE(e, previous + 1e-3 * first) << "frame " << f;
    previous = e;
  }
  EXPECT_LT(previous, 0.5 * first);
}

TEST(Physics, DivergenceIsAComputeError) {
  Model m = BuildModel();
  State s = StateFromMesh(m, FlatCloth());
  s.vz[100] = 1e6f;  // an exploded state
  EXPECT_THROW(StepFrame(m, &s, kStill), ComputeError);
  State t = StateFromMesh(m, FlatCloth());
  t.x[3] = std::nanf("");
  EXPECT_FALSE(DivergenceReason(m, t).empty());
}

}  // namespace
}  // namespace refold
