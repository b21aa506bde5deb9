#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <cmath>
#include <cstring>

#include "sim/run.h"
#include "sim/step.h"

namespace refold::sim {
namespace {

// A short single-handed manipulation keeps these tests fast.
const char* kShort = "1 1 nan nan -0.3 0";

TEST(RunManipulation, FollowsTheSequenceFrameConvention) {
  Model m = BuildModel();
  State s = StateFromMesh(m, FlatCloth());
  Sequence seq;
  manip::Manipulation man = manip::Manipulation::Parse(kShort);
  manip::Trajectory plan = manip::PlanTrajectory(man, FlatCloth());
  RunResult r = RunManipulation(m, man, RunOptions{}, &s, &seq);
  const int n = plan.motion_frames;
  ASSERT_EQ(r.motion_frames, n);
  ASSERT_EQ(seq.frames(), 1 + n + 40);
  ASSERT_EQ(seq.manipulation_count(), 1);
  EXPECT_EQ(seq.spans[0][0], 0);
  EXPECT_EQ(seq.spans[0][1], n + 40);
  EXPECT_EQ(seq.positions.size(), size_t(seq.frames()) * kVertices * 3);
  const int corner = VertexIndex(31, 31);
  for (int f = 0; f <= n; ++f) {
    EXPECT_EQ(seq.grasped[2 * f], corner) << f;
    EXPECT_EQ(seq.grasped[2 * f + 1], -1) << f;
    EXPECT_TRUE(std::isnan(seq.hands[6 * f + 3])) << f;
    // the held vertex is at the gripper
    EXPECT_NEAR(seq.positions[(size_t(f) * kVertices + corner) * 3], seq.hands[6 * f], 1e-6);
  }
  for (int f = 0; f < n; ++f) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(seq.motions[6 * f + k], seq.hands[6 * (f + 1) + k] - seq.hands[6 * f + k], 1e-6);
    }
  }
  for (int f = n; f < seq.frames(); ++f) {
    for (int k = 0; k < 6; ++k) EXPECT_EQ(seq.motions[6 * f + k], 0.0f) << f;
  }
  for (int f = n + 1; f < seq.frames(); ++f) {
    EXPECT_EQ(seq.grasped[2 * f], -1);
    EXPECT_TRUE(std::isnan(seq.hands[6 * f]));
  }
  // the release point: the grasp moved by d (0.3 normalized = 0.0514 m) along -x
  EXPECT_NEAR(seq.hands[6 * n] - seq.hands[0], -0.3 * 0.24 / 1.4, 1e-5);
  EXPECT_FALSE(s.holding(0));
}

TEST(RunManipulation, SecondManipulationStartsAtTheLastFrame) {
  Model m = BuildModel();
  State s = StateFromMesh(m, FlatCloth());
  Sequence seq;
  RunManipulation(m, manip::Manipulation::Parse(kShort), RunOptions{}, &s, &seq);
  const int last = seq.frames() - 1;
  Points end = seq.Frame(last);
  manip::Manipulation second = manip::Manipulation::Parse("-1 -1 nan nan 0.3 0.3");
  manip::Trajectory plan = manip::PlanTrajectory(second, end);
  RunManipulation(m, second, RunOptions{}, &s, &seq);
  ASSERT_EQ(seq.manipulation_count(), 2);
  EXPECT_EQ(seq.spans[1][0], last);
  EXPECT_EQ(seq.spans[1][1], last + plan.motion_frames + 40);
  EXPECT_EQ(seq.frames(), last + plan.motion_frames + 41);
  // the shared frame keeps its positions and takes the second manipulation's grasp
  EXPECT_EQ((seq.Frame(last) - end).norm(), 0.0f);
  EXPECT_EQ(seq.grasped[2 * last], VertexIndex(0, 0));
  EXPECT_NE(seq.motions[6 * last], 0.0f);
}

TEST(RunManipulation, TwoIdenticalRunsGiveIdenticalBytes) {
  Model m = BuildModel();
  Sequence a, b;
  for (Sequence* seq : {&a, &b}) {
    State s = StateFromMesh(m, FlatCloth());
    RunManipulation(m, manip::Manipulation::Parse("-1 -1 -1 1 1.4 0"), RunOptions{}, &s, seq);
  }
  ASSERT_EQ(a.positions.size(), b.positions.size());
  EXPECT_EQ(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * 4), 0);
  EXPECT_EQ(std::memcmp(a.hands.data(), b.hands.data(), a.hands.size() * 4), 0);
}

// Each frame depends only on (model, state, motions): not on what the thread simulated before
// (StepFrame's scratch buffers are per thread and reused).
TEST(StepFrame, DoesNotDependOnWhatTheThreadSimulatedBefore) {
  SimOptions slippery;
  slippery.table_friction = 0.08;
  const Model rough = BuildModel(), slick = BuildModel(Material::Named("default"), slippery);
  const manip::Trajectory plan =
      manip::PlanTrajectory(manip::Manipulation::Parse("1 1 nan nan -1.2 -0.4"), FlatCloth());
  auto drag = [&](const Model& m, int frames) {
    State s = StateFromMesh(m, FlatCloth());
    Grasp(m, &s, 0, plan.grasp_vertex[0]);
    for (int f = 0; f < frames; ++f) StepFrame(m, &s, plan.motions[f]);
    return s;
  };
  const State alone = drag(slick, 10);
  drag(rough, 30);  // something else first, on this thread
  const State after = drag(slick, 10);
  EXPECT_TRUE(alone.x == after.x && alone.y == after.y && alone.z == after.z);
  EXPECT_TRUE(alone.vx == after.vx && alone.vy == after.vy && alone.vz == after.vz);
}

TEST(RunManipulation, PushMovesTheTableOverTheGivenFrames) {
  Model m = BuildModel();
  State s = StateFromMesh(m, FlatCloth());
  Sequence seq;
  RunOptions o;
  o.push = {0.03, 0.0};
  o.push_from = 10;
  o.push_to = 20;
  RunManipulation(m, manip::Manipulation::Parse(kShort), o, &s, &seq);
  EXPECT_NEAR(seq.table[2 * 10], 0.0, 1e-9);
  EXPECT_NEAR(seq.table[2 * 15], 0.015, 1e-6);
  EXPECT_NEAR(seq.table[2 * 20], 0.03, 1e-6);
  EXPECT_NEAR(seq.table[2 * (seq.frames() - 1)], 0.03, 1e-6);
  o.push_to = 100000;
  State t = StateFromMesh(m, FlatCloth());
  EXPECT_THROWS_MESSAGE(RunManipulation(m, manip::Manipulation::Parse(kShort), o, &t, nullptr),
                        std::invalid_argument,
                        "RunOptions.push_to (100000) exceeds the manipulation's 68 frames");
}

TEST(GripperStrain, MeasuresHandsPulledApart) {
  Model m = BuildModel();
  State s = StateFromMesh(m, FlatCloth());
  Grasp(m, &s, 0, VertexIndex(0, 0));
  Grasp(m, &s, 1, VertexIndex(0, 31));
  EXPECT_NEAR(GripperStrain(m, s), 0.0, 1e-6);
  // each hand 2 cm outwards along y over 10 frames: 0.28 m apart, rest 0.24 m
  std::array<Eigen::Vector3d, 2> out = {Eigen::Vector3d(0, -0.002, 0), Eigen::Vector3d(0, 0.002, 0)};
  for (int f = 0; f < 10; ++f) StepFrame(m, &s, out);
  EXPECT_NEAR(GripperStrain(m, s), 0.28 / 0.24 - 1, 1e-5);
  EXPECT_GT(MaxStretchStrain(m, s), 0.05);
  Release(&s, 1);
  EXPECT_EQ(GripperStrain(m, s), 0.0);
}

}  // namespace
}  // namespace refold::sim
