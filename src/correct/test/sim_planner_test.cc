#include "correct/sim_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "core/metrics.h"
#include "core/normalize.h"
#include "core/test/expect_throws_message.h"
#include "correct/scenario.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold::correct {
namespace {

const manip::Manipulation kShort = manip::Manipulation::Parse("1 1 nan nan -0.3 0");

struct Case {
  sim::Model model = sim::BuildModel();
  Points start = FlatCloth();
  manip::Trajectory plan = manip::PlanTrajectory(kShort, start);
  ShapeEstimate now;
  Case() {
    now.mesh = start;
    now.grasped = plan.grasp_vertex;
  }
  // the open-loop outcome of `motions` from the start, through the controller
  Points OpenLoop(const HandMotions& motions) const {
    sim::State s = sim::StateFromMesh(model, start);
    sim::Grasp(model, &s, 0, plan.grasp_vertex[0]);
    sim::RunMotions(model, &s, motions, plan.motion_frames);
    return s.Positions();
  }
  HandMotions Shifted(Eigen::Vector3d d) const {  // release point moved by d (m)
    HandMotions m = plan.motions;
    for (int f = 0; f < plan.motion_frames; ++f) m[f][0] += d / plan.motion_frames;
    return m;
  }
  // the plan's path raised mid-course by up to `height` (m), to the same release point
  HandMotions Raised(double height) const {
    HandMotions m = plan.motions;
    const int frames = plan.motion_frames;
    for (int k = 0; k < frames; ++k) {
      m[k][0].z() += height * (std::sin(M_PI * (k + 1) / frames) - std::sin(M_PI * k / frames));
    }
    return m;
  }
};

TEST(SimPlanner, PredictsTheSimulatorsOwnOutcome) {
  Case c;
  SimPlanner planner(c.model, OptimizerOptions{}, c.plan.settle_frames);
  planner.Begin(c.start, c.start);
  // the reference is the dataset's own run of the manipulation (RunManipulation)
  sim::State run = sim::StateFromMesh(c.model, c.start);
  sim::RunManipulation(c.model, kShort, sim::RunOptions{}, &run, nullptr);
  EXPECT_EQ(MeanVertexError(planner.PredictOutcome(c.now, c.plan.motions), run.Positions()), 0.0);
  EXPECT_EQ(MeanVertexError(c.OpenLoop(c.plan.motions), run.Positions()), 0.0);
}

TEST(SimPlanner, CorrectionReachesAGoalAShiftedReleaseMade) {
  Case c;
  const Points goal = c.OpenLoop(c.Shifted({0.02, -0.015, 0}));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;  // run every step
  // where the release point went is read from where the fold lies: the world frame (in the
  // cloth frame part of a release shift is a shift of the whole cloth, which costs nothing)
  o.goal_frame = GoalFrame::kWorld;
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  planner.Begin(c.start, goal);
  HandMotions m = c.plan.motions;
  CorrectionSummary s = planner.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_LT(s.final_mse, 0.1 * s.initial_mse) << s.initial_mse << " -> " << s.final_mse;
  // it reports what it returns
  EXPECT_EQ(s.final_mse, NormalizedMse(InGoalFrame(c.OpenLoop(m), goal, o.goal_frame), goal));
  for (size_t f = c.plan.motion_frames; f < m.size(); ++f) EXPECT_EQ(m[f][0].norm(), 0.0);
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();
  for (int f = 0; f < c.plan.motion_frames; ++f) moved += m[f][0] - c.plan.motions[f][0];
  // along the fold the outcome follows the release point, so most of x is recovered (1.47 cm of
  // the 2 with isometric bending: the lifted corner's crease takes up the rest, and outcomes
  // 0.13 mm RMS apart come from the two releases); a sideways shift of this small corner fold
  // barely moves the outcome, so y is not
  EXPECT_NEAR(moved.x(), 0.02, 0.0075);
  EXPECT_EQ(moved.z(), 0.0);
}

TEST(SimPlanner, InTheClothFrameAPlanThatFoldsRightElsewhereIsLeftAlone) {
  Case c;
  Points goal = c.OpenLoop(c.plan.motions);
  goal.col(0).array() += 0.03f;  // the same fold 3 cm along x, as if the table had moved
  OptimizerOptions o;
  o.goal_frame = GoalFrame::kCloth;
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  planner.Begin(c.start, goal);
  HandMotions m = c.plan.motions;
  CorrectionSummary s = planner.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_LT(s.initial_mse, 1e-10);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(m, c.plan.motions);
  // the world frame sees a 3 cm error and moves the release point after it
  o.goal_frame = GoalFrame::kWorld;
  SimPlanner world(c.model, o, c.plan.settle_frames);
  world.Begin(c.start, goal);
  CorrectionSummary w = world.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_GT(w.initial_mse, 0.01);
  EXPECT_GT(w.iterations, 0);
}

TEST(SimPlanner, MidCourseShapingReachesWhatReleaseShiftsCannot) {
  Case c;
  // the goal: the plan's path raised mid-course by up to 3 cm, to the same release point
  const int frames = c.plan.motion_frames;
  const Points goal = c.OpenLoop(c.Raised(0.03));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;  // run every step
  SimPlanner release_only(c.model, o, c.plan.settle_frames);
  SimPlanner shaped(c.model, o, c.plan.settle_frames);
  shaped.ShapeMidCourse(true);
  HandMotions m_release = c.plan.motions, m_shaped = c.plan.motions;
  for (SimPlanner* p : {&release_only, &shaped}) p->Begin(c.start, goal);
  const CorrectionSummary a = release_only.Correct(c.now, goal, frames, &m_release);
  const CorrectionSummary b = shaped.Correct(c.now, goal, frames, &m_shaped);
  EXPECT_GT(a.initial_mse, 0);
  EXPECT_LT(b.final_mse, 0.5 * a.final_mse) << a.final_mse << " vs " << b.final_mse;
  // it reports what it returns
  EXPECT_EQ(b.final_mse,
            NormalizedMse(InGoalFrame(c.OpenLoop(m_shaped), goal, o.goal_frame), goal));
  for (size_t f = frames; f < m_shaped.size(); ++f) EXPECT_EQ(m_shaped[f][0].norm(), 0.0);
  // an offset that is zero at the release: the hand's path ends where the release shift puts it
  Eigen::Vector3d end_shaped = Eigen::Vector3d::Zero();
  for (int k = 0; k < frames; ++k) end_shaped += m_shaped[k][0] - c.plan.motions[k][0];
  EXPECT_NEAR(end_shaped.z(), 0.0, 1e-9) << "the release shift moves x and y only";
}

TEST(SimPlanner, TrustRegionsBoundTheReleaseShift) {
  Case c;
  const Points goal = c.OpenLoop(c.Shifted({0.04, 0, 0}));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;
  o.max_release_shift = 0.01 * kNormScale;        // 1 cm per correction
  o.max_total_release_shift = 0.015 * kNormScale;  // 1.5 cm in all
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  planner.Begin(c.start, goal);
  HandMotions m = c.plan.motions;
  auto moved = [&]() {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (int f = 0; f < c.plan.motion_frames; ++f) d += m[f][0] - c.plan.motions[f][0];
    return d.norm();
  };
  planner.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_NEAR(moved(), 0.01, 1e-6);  // it wants 4 cm, it gets the bound
  planner.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_NEAR(moved(), 0.015, 1e-6);  // the second correction stops at the total
}

// Runs `plan` open loop in a world whose table has friction `world_mu`, showing `check` the
// true mesh (with the plan's grasps) and the motions executed so far every 10 frames, as the
// controller does.
void WatchOpenLoopOn(
    const sim::Model& world, const manip::Trajectory& plan,
    const std::function<void(int, const ShapeEstimate&, const HandMotions&)>& check) {
  sim::State s = sim::StateFromMesh(world, FlatCloth());
  for (int h = 0; h < plan.hands; ++h) sim::Grasp(world, &s, h, plan.grasp_vertex[h]);
  HandMotions executed;
  for (int f = 0; f < plan.motion_frames; ++f) {
    if (f % 10 == 0) {
      ShapeEstimate now;
      now.mesh = s.Positions();
      now.grasped = plan.grasp_vertex;
      check(f, now, executed);
    }
    sim::StepFrame(world, &s, plan.motions[f]);
    executed.push_back(plan.motions[f]);
  }
}

void WatchOpenLoop(
    double world_mu, const manip::Trajectory& plan,
    const std::function<void(int, const ShapeEstimate&, const HandMotions&)>& check) {
  sim::SimOptions o;
  o.table_friction = world_mu;
  WatchOpenLoopOn(sim::BuildModel(sim::Material::Named("default"), o), plan, check);
}

// The friction the planner settles on watching `m` run on a table of friction `world_mu`.
double IdentifiedFriction(double world_mu, const manip::Manipulation& m) {
  const manip::Trajectory plan = manip::PlanTrajectory(m, FlatCloth());
  SimPlanner planner(sim::BuildModel(), OptimizerOptions{}, plan.settle_frames,
                     SimPlanner::DefaultFrictionCandidates());
  planner.Begin(FlatCloth(), FlatCloth());
  EXPECT_EQ(planner.friction(), 0.3);  // nominal until there is evidence
  WatchOpenLoop(world_mu, plan, [&](int, const ShapeEstimate& now, const HandMotions& executed) {
    planner.Observe(now, executed);
  });
  return planner.friction();
}

TEST(SimPlanner, IdentifiesTheTablesFrictionFromTheChecks) {
  // a dragged single corner: how far the rest of the cloth slides depends on the friction
  const manip::Manipulation drag = manip::Manipulation::Parse("1 1 nan nan -1.2 -0.4");
  EXPECT_EQ(IdentifiedFriction(0.3, drag), 0.3);
  const double slippery = IdentifiedFriction(0.05, drag);
  EXPECT_LE(slippery, 0.08) << "the candidates nearest 0.05 are 0.04 and 0.08";
  const double rough = IdentifiedFriction(0.8, drag);
  EXPECT_GE(rough, 0.6);
}

// The fabric the planner (a towel model, every other preset a candidate) settles on watching
// `m` run on a world of fabric `world`.
std::string IdentifiedFabric(const std::string& world, const manip::Manipulation& m) {
  const manip::Trajectory plan = manip::PlanTrajectory(m, FlatCloth());
  const sim::Model towel = sim::BuildModel();
  SimPlanner planner(towel, OptimizerOptions{}, plan.settle_frames, {},
                     SimPlanner::FabricCandidates(towel.material));
  planner.Begin(FlatCloth(), FlatCloth());
  EXPECT_EQ(planner.fabric(), "default");  // nominal until there is evidence
  WatchOpenLoopOn(sim::BuildModel(sim::Material::Named(world)), plan,
                  [&](int, const ShapeEstimate& now, const HandMotions& executed) {
                    planner.Observe(now, executed);
                  });
  return planner.fabric();
}

TEST(SimPlanner, IdentifiesTheClothsFabricFromTheChecks) {
  const manip::Manipulation diagonal = manip::Manipulation::Parse("-1 -1 nan nan 1.4 1.4");
  EXPECT_EQ(IdentifiedFabric("default", diagonal), "default");
  EXPECT_EQ(IdentifiedFabric("swimsuit", diagonal), "swimsuit");
}

// An estimate made with the nominal model carries the nominal fabric: here the estimate is a
// towel's own open-loop fold (which every replay on the towel model reproduces exactly), while
// the camera's points are the world's swimsuit. Scored against the mesh, the towel would win;
// scored against the points, one of the two stiffest presets does (the swimsuit or the
// sweater: from the towel's shape their replays part by little).
TEST(SimPlanner, IdentifiesTheFabricFromThePointsWhenTheEstimateIsTheNominalModels) {
  const manip::Manipulation diagonal = manip::Manipulation::Parse("-1 -1 nan nan 1.4 1.4");
  const manip::Trajectory plan = manip::PlanTrajectory(diagonal, FlatCloth());
  const sim::Model towel = sim::BuildModel(),
                   world = sim::BuildModel(sim::Material::Named("swimsuit"));
  SimPlanner planner(towel, OptimizerOptions{}, plan.settle_frames, {},
                     SimPlanner::FabricCandidates(towel.material));
  planner.Begin(FlatCloth(), FlatCloth());
  sim::State w = sim::StateFromMesh(world, FlatCloth()), t = sim::StateFromMesh(towel, FlatCloth());
  for (int h = 0; h < plan.hands; ++h) {
    sim::Grasp(world, &w, h, plan.grasp_vertex[h]);
    sim::Grasp(towel, &t, h, plan.grasp_vertex[h]);
  }
  HandMotions executed;
  for (int f = 0; f < plan.motion_frames; ++f) {
    if (f % 10 == 0) {
      ShapeEstimate now;
      now.mesh = t.Positions();
      now.observed = w.Positions();
      now.grasped = plan.grasp_vertex;
      planner.Observe(now, executed);
    }
    sim::StepFrame(world, &w, plan.motions[f]);
    sim::StepFrame(towel, &t, plan.motions[f]);
    executed.push_back(plan.motions[f]);
  }
  EXPECT_TRUE(planner.fabric() == "swimsuit" || planner.fabric() == "sweater") << planner.fabric();
}

// Each fabric candidate keeps the nominal model's table friction, and the nominal material is
// not a candidate of its own.
TEST(SimPlanner, FabricCandidatesAreTheOtherPresetsAtTheNominalFriction) {
  sim::Material towel = sim::Material::Named("default");
  towel.table_friction = 0.2;
  const std::vector<sim::Material> c = SimPlanner::FabricCandidates(towel);
  ASSERT_EQ(c.size(), sim::Material::Names().size() - 1);
  for (const sim::Material& m : c) {
    EXPECT_NE(m.name, "default");
    EXPECT_EQ(m.table_friction, 0.2);
  }
  SimPlanner planner(sim::BuildModel(), OptimizerOptions{}, 40, {0.1}, c);
  EXPECT_EQ(planner.candidates(), (std::vector<double>{0.3, 0.1, 0.3, 0.3, 0.3}));
  EXPECT_EQ(planner.Belief(), "friction 0.3, fabric default");
  EXPECT_EQ(SimPlanner(sim::BuildModel(), OptimizerOptions{}, 40).Belief(), "");
}

// The world's state and executed motions at frame `until` of the plan of `m` (checks every 10).
struct MidRun {
  sim::Model model = sim::BuildModel();
  manip::Trajectory plan;
  sim::State state;
  HandMotions executed;
  std::function<Eigen::Vector2d(int)> table;  ///< the table's motion per frame (none: still)
  MidRun(const manip::Manipulation& m, int until, std::vector<SimPlanner*> observers,
         std::function<Eigen::Vector2d(int)> table_motion = nullptr)
      : plan(manip::PlanTrajectory(m, FlatCloth())), table(std::move(table_motion)) {
    state = sim::StateFromMesh(model, FlatCloth());
    for (int h = 0; h < plan.hands; ++h) sim::Grasp(model, &state, h, plan.grasp_vertex[h]);
    for (int f = 0; f < until; ++f) {
      if (f % 10 == 0) {
        for (SimPlanner* o : observers) o->Observe(Now(), executed);
      }
      sim::StepFrame(model, &state, plan.motions[f], Table(f));
      executed.push_back(plan.motions[f]);
    }
  }
  Eigen::Vector2d Table(int f) const { return table ? table(f) : Eigen::Vector2d::Zero(); }
  ShapeEstimate Now() const {
    ShapeEstimate e;
    e.mesh = state.Positions();
    e.grasped = state.grasped;
    return e;
  }
  HandMotions Remaining() const { return {plan.motions.begin() + executed.size(), plan.motions.end()}; }
  Points Outcome() const {  // the world's own outcome of the rest of the plan
    sim::State s = state;
    const int from = static_cast<int>(executed.size());
    sim::RunMotions(model, &s, Remaining(), plan.motion_frames - from,
                    [&](int k) { return Table(from + k); });
    return s.Positions();
  }
};

TEST(SimPlanner, PredictsMidMotionWithTheVelocitiesOfItsReplay) {
  const manip::Manipulation fold = manip::Manipulation::Parse("1 -1 1 1 -1.4 0");
  const int frame = 60;  // mid-fold: the flap is in the air and moving
  SimPlanner twin(sim::BuildModel(), OptimizerOptions{}, 40);
  twin.Begin(FlatCloth(), FlatCloth());
  MidRun run(fold, frame, {&twin});
  twin.Observe(run.Now(), run.executed);
  SimPlanner at_rest(sim::BuildModel(), OptimizerOptions{}, 40);  // never observed: no velocities
  at_rest.Begin(FlatCloth(), FlatCloth());
  const Points truth = run.Outcome();
  const double with_twin = MeanVertexError(twin.PredictOutcome(run.Now(), run.Remaining()), truth);
  const double without = MeanVertexError(at_rest.PredictOutcome(run.Now(), run.Remaining()), truth);
  // the model is the world and the checks see its exact mesh, so the replays' velocities are the
  // world's up to float rounding of the restarted states
  EXPECT_LT(with_twin, 1e-4);
  // measured 9.9x (1.24e-5 against 1.26e-6); the ratio moves with the float rounding of the
  // fold, hence the bound at 5x
  EXPECT_GT(without, 5 * with_twin) << "starting at rest should have cost something";
}

TEST(SimPlanner, PredictsAPushItIsToldOf) {
  const manip::Manipulation fold = manip::Manipulation::Parse("1 -1 1 1 -1.4 0");
  // the push scenario's shape: 3 cm along -x over frames [10, 50)
  auto push = [](int f) {
    return f >= 10 && f < 50 ? Eigen::Vector2d(-0.03 / 40, 0) : Eigen::Vector2d::Zero();
  };
  SimPlanner oracle(sim::BuildModel(), OptimizerOptions{}, 40);
  oracle.SetTableMotion(push);
  oracle.Begin(FlatCloth(), FlatCloth());
  SimPlanner blind(sim::BuildModel(), OptimizerOptions{}, 40);
  blind.Begin(FlatCloth(), FlatCloth());
  const int frame = 30;  // the push is under way
  MidRun run(fold, frame, {&oracle, &blind}, push);
  for (SimPlanner* p : {&oracle, &blind}) p->Observe(run.Now(), run.executed);
  const Points truth = run.Outcome();
  const double told = MeanVertexError(oracle.PredictOutcome(run.Now(), run.Remaining()), truth);
  const double not_told = MeanVertexError(blind.PredictOutcome(run.Now(), run.Remaining()), truth);
  EXPECT_LT(told, 1e-4);
  EXPECT_GT(not_told, 0.01) << "20 more frames of the push move the cloth by ~1.5 cm";
}

TEST(SimPlanner, CarriesItsJacobianToTheNextCorrection) {
  Case c;
  const Points goal = c.OpenLoop(c.Shifted({0.03, 0, 0}));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;  // run every step
  o.max_release_shift = 0.01 * kNormScale;  // 1 cm per correction: the first cannot finish
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  planner.Begin(c.start, goal);
  HandMotions m = c.plan.motions;
  planner.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_GE(planner.jacobians(), 1);
  // the same second correction by the warm planner and by a fresh one
  HandMotions warm_m = m, cold_m = m;
  const CorrectionSummary warm = planner.Correct(c.now, goal, c.plan.motion_frames, &warm_m);
  SimPlanner fresh(c.model, o, c.plan.settle_frames);
  fresh.Begin(c.start, goal);
  const CorrectionSummary cold = fresh.Correct(c.now, goal, c.plan.motion_frames, &cold_m);
  EXPECT_LT(warm.final_mse, warm.initial_mse);
  EXPECT_LT(warm.rollouts, cold.rollouts) << "warm " << warm.rollouts << ", cold " << cold.rollouts;
  EXPECT_LT(warm.final_mse, 2 * cold.final_mse) << warm.final_mse << " vs " << cold.final_mse;
}

// --one-step: a correction is one step checked by one rollout, plus one per parameter when the
// Jacobian is fresh; over several checks the corrections still converge.
TEST(SimPlanner, OneStepCorrectionsCostOneRolloutWithACarriedJacobian) {
  Case c;
  const Points goal = c.OpenLoop(c.Shifted({0.03, 0, 0}));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;
  o.goal_frame = GoalFrame::kWorld;  // a release shift shows as such (see above)
  o.gauss_newton.one_step = true;
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  planner.Begin(c.start, goal);
  HandMotions m = c.plan.motions;
  double first_loss = 0, last_loss = 0;
  for (int k = 0; k < 5; ++k) {
    planner.PredictOutcome(c.now, m);  // the check's prediction, which the correction reuses
    const CorrectionSummary s = planner.Correct(c.now, goal, c.plan.motion_frames, &m);
    EXPECT_EQ(s.iterations, 1) << k;
    // one hand: 2 Jacobian columns the first time, then only the step's own rollout
    EXPECT_EQ(s.rollouts, k == 0 ? 3 : 1) << k;
    EXPECT_LE(s.final_mse, s.initial_mse) << k;
    if (k == 0) first_loss = s.initial_mse;
    last_loss = s.final_mse;
  }
  EXPECT_LT(last_loss, 0.1 * first_loss) << first_loss << " -> " << last_loss;
  EXPECT_EQ(planner.jacobians(), 1);
}

// Prepare (realtime, before the robot moves) computes the Jacobian the first correction needs,
// so that correction costs only its step's rollout; with a Jacobian carried it does nothing.
TEST(SimPlanner, PrepareLeavesTheFirstCorrectionOneRollout) {
  Case c;
  const Points goal = c.OpenLoop(c.Shifted({0.03, 0, 0}));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;
  o.goal_frame = GoalFrame::kWorld;
  o.gauss_newton.one_step = true;
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  planner.Begin(c.start, goal);
  HandMotions m = c.plan.motions;
  planner.PredictOutcome(c.now, m);
  planner.Prepare(c.now, goal, c.plan.motion_frames, m);
  EXPECT_EQ(planner.jacobians(), 1);
  EXPECT_TRUE(m == c.plan.motions);
  planner.Prepare(c.now, goal, c.plan.motion_frames, m);
  EXPECT_EQ(planner.jacobians(), 1);
  const CorrectionSummary s = planner.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_EQ(s.rollouts, 1);
  EXPECT_LT(s.final_mse, 0.5 * s.initial_mse) << s.initial_mse << " -> " << s.final_mse;
  EXPECT_EQ(planner.jacobians(), 1);
}

// Prepare computes a Jacobian on every friction candidate, before any evidence: the first
// correction steps at once with the model the checks identify by then, and carries it on.
TEST(SimPlanner, PreparesAJacobianOnEveryFrictionCandidate) {
  const manip::Trajectory plan =
      manip::PlanTrajectory(manip::Manipulation::Parse("1 1 nan nan -1.2 -0.4"), FlatCloth());
  OptimizerOptions o;
  o.loss_threshold = 1e-30;  // every correction steps
  o.gauss_newton.one_step = true;
  const std::vector<double> candidates = SimPlanner::DefaultFrictionCandidates();
  SimPlanner planner(sim::BuildModel(), o, plan.settle_frames, candidates);
  const Points goal = FlatCloth();  // anything the plan misses
  planner.Begin(FlatCloth(), goal);
  std::vector<CorrectionSummary> corrections;  // at frames 30 and 40
  std::vector<double> friction;                // identified at those frames
  WatchOpenLoop(0.05, plan, [&](int f, const ShapeEstimate& now, const HandMotions& executed) {
    planner.Observe(now, executed);
    HandMotions rest(plan.motions.begin() + f, plan.motions.end());
    const int free = plan.motion_frames - f;
    if (f == 0) {
      planner.Prepare(now, goal, free, rest);
      EXPECT_EQ(planner.jacobians(), static_cast<int>(candidates.size()));
    }
    if (f == 30 || f == 40) {
      friction.push_back(planner.friction());
      planner.PredictOutcome(now, rest);
      corrections.push_back(planner.Correct(now, goal, free, &rest));
    }
  });
  ASSERT_EQ(corrections.size(), 2u);
  EXPECT_LE(friction[0], 0.08);  // identified: not the nominal model
  EXPECT_EQ(friction[1], friction[0]);
  for (const CorrectionSummary& c : corrections) {
    EXPECT_EQ(c.rollouts, 1);  // the step's own: its Jacobian was prepared, then carried
    EXPECT_LT(c.final_mse, c.initial_mse);
  }
  EXPECT_EQ(planner.jacobians(), static_cast<int>(candidates.size()));
}

// A candidate's Jacobian, prepared beside the model it predicts with, is the one it would
// prepare predicting with that candidate: two planners that differ only in which of the same
// two frictions is nominal correct alike once the checks identify the other.
TEST(SimPlanner, PreparesEachCandidatesJacobianAsItsOwnModels) {
  const manip::Trajectory plan =
      manip::PlanTrajectory(manip::Manipulation::Parse("1 1 nan nan -1.2 -0.4"), FlatCloth());
  OptimizerOptions o;
  o.loss_threshold = 1e-30;
  o.gauss_newton.one_step = true;
  sim::SimOptions slippery;
  slippery.table_friction = 0.08;
  SimPlanner rough_nominal(sim::BuildModel(), o, plan.settle_frames, {0.08});
  // Material{}, as BuildModel() (Named("default") differs in the last digits)
  SimPlanner slippery_nominal(sim::BuildModel(sim::Material{}, slippery), o, plan.settle_frames,
                              {0.3});
  const Points goal = FlatCloth();
  std::vector<HandMotions> corrected;
  for (SimPlanner* planner : {&rough_nominal, &slippery_nominal}) {
    planner->Begin(FlatCloth(), goal);
    WatchOpenLoop(0.05, plan, [&](int f, const ShapeEstimate& now, const HandMotions& executed) {
      planner->Observe(now, executed);
      HandMotions rest(plan.motions.begin() + f, plan.motions.end());
      const int free = plan.motion_frames - f;
      if (f == 0) planner->Prepare(now, goal, free, rest);
      if (f == 30) {
        EXPECT_EQ(planner->friction(), 0.08);
        planner->PredictOutcome(now, rest);
        EXPECT_EQ(planner->Correct(now, goal, free, &rest).rollouts, 1);
        corrected.push_back(rest);
      }
    });
  }
  ASSERT_EQ(corrected.size(), 2u);
  EXPECT_TRUE(corrected[0] == corrected[1]);
  const HandMotions unchanged(plan.motions.begin() + 30, plan.motions.end());
  EXPECT_FALSE(corrected[0] == unchanged);
}

// A candidate whose replays are far off is no longer replayed or chosen; the identified one
// stays. (On a table of 0.05 this drag rules nothing out: the others' scores stay within 2-5
// times the best's.)
TEST(SimPlanner, RulesOutTheFrictionsTheChecksContradict) {
  const manip::Manipulation drag = manip::Manipulation::Parse("1 1 nan nan -1.2 -0.4");
  const manip::Trajectory plan = manip::PlanTrajectory(drag, FlatCloth());
  for (const double world_mu : {0.3, 0.8}) {
    SimPlanner planner(sim::BuildModel(), OptimizerOptions{}, plan.settle_frames,
                       SimPlanner::DefaultFrictionCandidates());
    planner.Begin(FlatCloth(), FlatCloth());
    EXPECT_EQ(planner.candidates(), (std::vector<double>{0.3, 0.04, 0.08, 0.15, 0.6}));
    WatchOpenLoop(world_mu, plan, [&](int, const ShapeEstimate& now, const HandMotions& executed) {
      planner.Observe(now, executed);
    });
    const std::vector<double> left = planner.candidates();
    EXPECT_LT(left.size(), 5u) << world_mu;
    EXPECT_NE(std::find(left.begin(), left.end(), planner.friction()), left.end());
    EXPECT_EQ(std::find(left.begin(), left.end(), 0.04), left.end()) << world_mu;  // the farthest off
  }
}

// A push carries the cloth with the table: replayed on a still table, every low friction fits
// the checks somewhat better than the nominal one (2.9-4.4x at frames 20-40 of this fold in
// Table IV's push), which is no reason to switch; a slip to 0.175 fits the 0.15 candidate 24x
// better at frame 20.
TEST(SimPlanner, APushIsNotTakenForAFriction) {
  const manip::Manipulation m = manip::Manipulation::Parse("-1 -1 1 1 -0.58 0.54");
  const manip::Trajectory plan = manip::PlanTrajectory(m, FlatCloth());
  const Disturbance push = MakeDisturbance(Scenario::kPush, m, plan.motion_frames);
  SimPlanner planner(sim::BuildModel(), OptimizerOptions{}, plan.settle_frames,
                     SimPlanner::DefaultFrictionCandidates());
  planner.Begin(FlatCloth(), FlatCloth());
  std::vector<double> used;  // the friction after each check
  const sim::Model model = sim::BuildModel();
  sim::State world = sim::StateFromMesh(model, FlatCloth());
  for (int h = 0; h < plan.hands; ++h) sim::Grasp(model, &world, h, plan.grasp_vertex[h]);
  HandMotions executed;
  for (int f = 0; f <= plan.motion_frames / 2; ++f) {
    if (f % 10 == 0) {
      ShapeEstimate now;
      now.mesh = world.Positions();
      now.grasped = world.grasped;
      planner.Observe(now, executed);
      used.push_back(planner.friction());
    }
    sim::StepFrame(model, &world, plan.motions[f], push.TableMotion(f));
    executed.push_back(plan.motions[f]);
  }
  for (double mu : used) EXPECT_EQ(mu, 0.3);
}

// A model that replays the world exactly (a score of 0) gives no scale to rule the others out
// against. Here the robot's simulator is the world's, to the bit, and the first replay (from
// the cloth at rest) is exact; later ones start from the estimate, not the world's state, and
// are not.
TEST(SimPlanner, AnExactReplayRulesNothingOut) {
  const manip::Trajectory plan =
      manip::PlanTrajectory(manip::Manipulation::Parse("1 1 nan nan -1.2 -0.4"), FlatCloth());
  sim::SimOptions rough;
  rough.table_friction = 0.3;  // as WatchOpenLoop builds its world
  SimPlanner planner(sim::BuildModel(sim::Material::Named("default"), rough), OptimizerOptions{},
                     plan.settle_frames, SimPlanner::DefaultFrictionCandidates());
  planner.Begin(FlatCloth(), FlatCloth());
  std::vector<size_t> left;  // candidates after the checks at frames 10 and 20
  WatchOpenLoop(0.3, plan, [&](int f, const ShapeEstimate& now, const HandMotions& executed) {
    planner.Observe(now, executed);
    if (f == 10 || f == 20) left.push_back(planner.candidates().size());
  });
  EXPECT_EQ(left, (std::vector<size_t>{5, 1}));
  EXPECT_EQ(planner.friction(), 0.3);
}

TEST(SimPlanner, DoesNotRepeatASearchThatStalled) {
  Case c;
  // a goal the release points cannot reach: the path raised mid-course (as above)
  const int frames = c.plan.motion_frames;
  const Points goal = c.OpenLoop(c.Raised(0.03));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;  // run every step
  o.gauss_newton.skip_stalled = true;
  // from Begin, corrections from the same state gain less and less, until one gains under
  // kMinGain
  auto stalled = [&](SimPlanner* planner, HandMotions* m) {
    planner->Begin(c.start, goal);
    *m = c.plan.motions;
    for (int k = 0; k < 8; ++k) {
      const CorrectionSummary s = planner->Correct(c.now, goal, frames, m);
      EXPECT_FALSE(s.skipped) << k;
      if (s.final_loss > (1 - SimPlanner::kMinGain) * s.initial_loss) return true;
    }
    return false;
  };
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  HandMotions m;
  ASSERT_TRUE(stalled(&planner, &m));
  const HandMotions at_stall = m;
  const CorrectionSummary again = planner.Correct(c.now, goal, frames, &m);
  EXPECT_TRUE(again.skipped);
  EXPECT_EQ(again.iterations, 0);
  EXPECT_LE(again.rollouts, 1) << "at most the rollout of the plan itself";
  EXPECT_TRUE(m == at_stall);
  // it searches again once the horizon has halved
  ASSERT_TRUE(stalled(&planner, &m));
  EXPECT_FALSE(planner.Correct(c.now, goal, frames / 2, &m).skipped);
  // or the loss has grown by kMinGain
  ASSERT_TRUE(stalled(&planner, &m));
  Points farther = goal;
  farther.col(2).array() += 0.01f;  // 1 cm higher everywhere
  EXPECT_FALSE(planner.Correct(c.now, farther, frames, &m).skipped);
  // (and after Begin: `stalled` begins anew on a stalled planner and expects a search)
  // by default it searches again every time
  o.gauss_newton.skip_stalled = false;
  SimPlanner always(c.model, o, c.plan.settle_frames);
  ASSERT_TRUE(stalled(&always, &m));
  EXPECT_FALSE(always.Correct(c.now, goal, frames, &m).skipped);
}

TEST(SimPlanner, RolloutsOnThreadsChangeNothingButTheTime) {
  Case c;
  const Points goal = c.OpenLoop(c.Shifted({0.02, -0.015, 0}));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;  // run every step
  o.goal_frame = GoalFrame::kWorld;
  HandMotions serial_m = c.plan.motions, threaded_m = c.plan.motions;
  SimPlanner serial(c.model, o, c.plan.settle_frames);
  o.gauss_newton.rollout_threads = 3;  // more threads than some batches have rollouts
  SimPlanner threaded(c.model, o, c.plan.settle_frames);
  for (SimPlanner* p : {&serial, &threaded}) p->Begin(c.start, goal);
  const CorrectionSummary a = serial.Correct(c.now, goal, c.plan.motion_frames, &serial_m);
  const CorrectionSummary b = threaded.Correct(c.now, goal, c.plan.motion_frames, &threaded_m);
  EXPECT_GT(a.iterations, 0);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.final_loss, b.final_loss);
  EXPECT_TRUE(serial_m == threaded_m);
  // the threaded one also simulates each half step its full step made unnecessary
  EXPECT_GE(b.rollouts, a.rollouts);
}

// The friction candidates' replays at the checks share the threads too: the same scores, the
// same friction, the same predictions.
TEST(SimPlanner, ReplaysOnThreadsChangeNothing) {
  const manip::Trajectory plan =
      manip::PlanTrajectory(manip::Manipulation::Parse("1 1 nan nan -1.2 -0.4"), FlatCloth());
  OptimizerOptions o;
  SimPlanner serial(sim::BuildModel(), o, plan.settle_frames,
                    SimPlanner::DefaultFrictionCandidates());
  o.gauss_newton.rollout_threads = 2;
  SimPlanner threaded(sim::BuildModel(), o, plan.settle_frames,
                      SimPlanner::DefaultFrictionCandidates());
  for (SimPlanner* p : {&serial, &threaded}) p->Begin(FlatCloth(), FlatCloth());
  // the world slips; both planners watch the same checks
  WatchOpenLoop(0.1, plan, [&](int f, const ShapeEstimate& now, const HandMotions& executed) {
    serial.Observe(now, executed);
    threaded.Observe(now, executed);
    EXPECT_EQ(serial.friction(), threaded.friction()) << f;
    if (f % 40 == 0) {  // the twins' velocities seed the predictions
      const HandMotions rest(plan.motions.begin() + f, plan.motions.end());
      EXPECT_EQ(
          MeanVertexError(serial.PredictOutcome(now, rest), threaded.PredictOutcome(now, rest)),
          0.0)
          << f;
    }
  });
  EXPECT_NE(serial.friction(), 0.3);  // it did identify something
}

TEST(SimPlanner, StopsAtItsTimeLimit) {
  Case c;
  const Points goal = c.OpenLoop(c.Shifted({0.03, 0, 0}));
  OptimizerOptions o;
  o.loss_threshold = 1e-30;
  o.time_limit_s = 1e-9;  // spent by the base rollout: no step may start
  SimPlanner planner(c.model, o, c.plan.settle_frames);
  planner.Begin(c.start, goal);
  HandMotions m = c.plan.motions;
  const CorrectionSummary s = planner.Correct(c.now, goal, c.plan.motion_frames, &m);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_EQ(s.rollouts, 1);
  EXPECT_TRUE(m == c.plan.motions) << "the plan found so far is the plan it was given";
}

TEST(SimPlanner, RejectsInvalidFrictionCandidates) {
  for (const std::vector<double>& bad : {std::vector<double>{0.1, -0.2}, {std::nan("")}}) {
    EXPECT_THROWS_MESSAGE(SimPlanner(sim::BuildModel(), OptimizerOptions{}, 40, bad),
                          std::invalid_argument,
                          "SimPlanner: friction candidates must be finite and >= 0");
  }
}

}  // namespace
}  // namespace refold::correct
