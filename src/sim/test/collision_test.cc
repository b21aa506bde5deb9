// The collision candidates (sim/collision.h) against a brute-force search over all vertex pairs.

#include "sim/collision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <vector>

#include "core/grid.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold::sim {
namespace {

// Every pair i < j closer than `radius` whose rest distance exceeds model.collision_exclude,
// with its target, by i then j.
std::vector<std::tuple<int, int, float>> BruteForce(const Model& model, const State& s,
                                                    float radius) {
  std::vector<std::tuple<int, int, float>> out;
  const double exclude = model.collision_exclude;
  for (int i = 0; i < model.n; ++i) {
    for (int j = i + 1; j < model.n; ++j) {
      const double d = (s.Position(i) - s.Position(j)).norm();
      const double rest = model.RestDistance(i, j);
      if (d < radius && rest > exclude) {
        out.emplace_back(i, j, static_cast<float>(std::min(model.options.thickness, rest)));
      }
    }
  }
  return out;
}

// A half fold and a dragged corner, each settled, and the half fold three quarters through
// (the flap in the air above the base).
std::vector<State> Shapes(const Model& model) {
  std::vector<State> shapes;
  for (const char* m : {"-1 -1 -1 1 1.4 0", "1 1 nan nan -1.2 -0.4"}) {
    State s = StateFromMesh(model, FlatCloth());
    RunManipulation(model, manip::Manipulation::Parse(m), RunOptions{}, &s, nullptr);
    shapes.push_back(s);
  }
  State mid = StateFromMesh(model, FlatCloth());
  const manip::Trajectory plan =
      manip::PlanTrajectory(manip::Manipulation::Parse("-1 -1 -1 1 1.4 0"), FlatCloth());
  for (int h = 0; h < plan.hands; ++h) Grasp(model, &mid, h, plan.grasp_vertex[h]);
  for (int f = 0; f < plan.motion_frames * 3 / 4; ++f) StepFrame(model, &mid, plan.motions[f]);
  shapes.push_back(mid);
  return shapes;
}

TEST(CollisionPairs, AreEveryClosePairOfDistantVerticesInOrderOfTheFirst) {
  // the springs fold the flap flatter onto the cloth than isometric bending (whose folds leave
  // 17 close pairs in one of these shapes), so the search has many pairs to find
  SimOptions springs;
  springs.bending = BendingModel::kSprings;
  const Model model = BuildModel(Material{}, springs);
  const float radius = static_cast<float>(model.options.thickness + model.options.collision_margin);
  HashGrid grid;
  CollisionPairs pairs;
  for (const State& s : Shapes(model)) {
    FindCollisionPairs(model, s.x.data(), s.y.data(), s.z.data(), radius, &grid, &pairs);
    const auto expected = BruteForce(model, s, radius);
    ASSERT_GT(expected.size(), 50u) << "the shape should have layers close together";
    std::vector<std::tuple<int, int, float>> found;
    for (int c = 0; c < pairs.size(); ++c) {
      ASSERT_LT(pairs.a[c], pairs.b[c]);
      if (c > 0) {
        ASSERT_LE(pairs.a[c - 1], pairs.a[c]) << "ordered by the first vertex";
      }
      found.emplace_back(pairs.a[c], pairs.b[c], pairs.target[c]);
    }
    std::sort(found.begin(), found.end());
    ASSERT_EQ(found.size(), expected.size());
    for (size_t k = 0; k < found.size(); ++k) {
      EXPECT_EQ(std::get<0>(found[k]), std::get<0>(expected[k])) << k;
      EXPECT_EQ(std::get<1>(found[k]), std::get<1>(expected[k])) << k;
      EXPECT_NEAR(std::get<2>(found[k]), std::get<2>(expected[k]), 1e-6) << k;
    }
  }
}

TEST(CollisionPairs, FindNoneOnAFlatCloth) {
  // neighbours on the grid are kept apart by their springs, not by collisions
  const Model model = BuildModel();
  const State s = StateFromMesh(model, FlatCloth());
  HashGrid grid;
  CollisionPairs pairs;
  FindCollisionPairs(model, s.x.data(), s.y.data(), s.z.data(), 0.012f, &grid, &pairs);
  EXPECT_EQ(pairs.size(), 0);
}

}  // namespace
}  // namespace refold::sim
