#include "eval/fabrics.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/grid.h"
#include "core/metrics.h"
#include "core/test/expect_throws_message.h"

namespace refold::eval {
namespace {

// One goal, the simulator's own mesh and planner (no nets), no start perturbation.
FabricsEvalOptions HalfFoldOptions(std::vector<std::string> fabrics) {
  FabricsEvalOptions o;
  o.fold.estimate = EstimateKind::kSim;
  o.fold.planner = PlannerKind::kSim;
  o.goals = {{"half", manip::Manipulation::Parse("-1 -1 -1 1 1.4 0")}};
  o.fabrics = std::move(fabrics);
  o.perturbation.translation = 0;
  o.perturbation.rotation_deg = 0;
  o.progress = false;
  return o;
}

// On the goals' own fabric, from the unperturbed start, the robot whose simulator is the world
// folds exactly onto the goal and never corrects; on another fabric the goal is its own fold's
// distance away, the same number as the two folds simulated here apart from the experiment.
TEST(FabricsEval, TheGoalFabricReachesItsGoalAndAnotherFoldsItsOwnWay) {
  const FabricsEvalOptions o = HalfFoldOptions({"default", "swimsuit"});
  const FabricsResult r = RunFabricsEval(Models{}, o);
  const auto& towel = r.report["fabrics"]["default"];
  EXPECT_NEAR(towel["without_correction"]["error"].get<double>(), 0, 1e-6);
  EXPECT_NEAR(towel["with_correction"]["iou"].get<double>(), 1, 1e-6);
  EXPECT_EQ(r.report["runs"][0]["corrections"], 0);
  EXPECT_EQ(towel["goal_difference"], 0);

  FoldOptions swimsuit = o.fold;
  swimsuit.material = sim::Material::Named("swimsuit");
  const Points own = UndisturbedOutcome(FlatCloth(), o.goals[0].manipulation, swimsuit);
  const Points goal = UndisturbedOutcome(FlatCloth(), o.goals[0].manipulation, o.fold);
  const double apart = MeanVertexError(InGoalFrame(own, goal, GoalFrame::kCloth), goal);
  EXPECT_GT(apart, 0.005);
  EXPECT_NEAR(r.report["fabrics"]["swimsuit"]["goal_difference"].get<double>(), apart, 1e-9);
  ASSERT_EQ(r.outcomes.size(), 2u);
  ASSERT_EQ(r.goals.size(), 1u);
  EXPECT_EQ(r.report["runs"][1]["fabric"], "swimsuit");
  EXPECT_EQ(r.report["settings"]["perturbation"]["rotation_deg"], 0);
}

// Bad lists name what is wrong.
TEST(FabricsEval, ValidateNamesTheProblem) {
  FabricsEvalOptions o = HalfFoldOptions({"default", "default"});
  EXPECT_THROWS_MESSAGE(o.Validate(), InputError, "fabric 'default' given twice");
  o.fabrics = {};
  EXPECT_THROWS_MESSAGE(o.Validate(), InputError, "no fabrics");
  o.fabrics = {"towel"};
  EXPECT_THROW(o.Validate(), InputError);
  o.fabrics = {"default"};
  o.goals = {};
  EXPECT_THROWS_MESSAGE(o.Validate(), InputError, "no goals");
  o = HalfFoldOptions({"default"});
  o.jobs = 0;
  EXPECT_THROWS_MESSAGE(o.Validate(), InputError, "--jobs must be in [1, 256], got 0");
}

// The settings name the robot's cloth beside the world's: the world's when it is not set.
TEST(FoldSettings, NameTheRobotsMaterial) {
  FoldOptions o;
  o.material = sim::Material::Named("tshirt");
  EXPECT_EQ(FoldSettings(o)["robot_material"], "tshirt");
  o.robot_material = sim::Material::Named("default");
  EXPECT_EQ(FoldSettings(o)["robot_material"], "default");
  EXPECT_EQ(FoldSettings(o)["material"], "tshirt");
}

}  // namespace
}  // namespace refold::eval
