#include "correct/scenario.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/metrics.h"
#include "core/test/expect_throws_message.h"

namespace refold::correct {
namespace {

TEST(Scenario, ParsesKnownNamesAndRejectsOthers) {
  EXPECT_EQ(ParseScenario("none"), Scenario::kNone);
  EXPECT_EQ(ParseScenario("slip"), Scenario::kSlip);
  EXPECT_EQ(ParseScenario("push"), Scenario::kPush);
  EXPECT_THROWS_MESSAGE(ParseScenario("wind"), InputError,
                        "unknown scenario 'wind' (known: none, slip, push)");
  for (Scenario s : AllScenarios()) EXPECT_EQ(ParseScenario(ToString(s)), s);
}

TEST(Scenario, PushMovesTheTableOnlyOnItsFramesAlongTheDisplacement) {
  manip::Manipulation m = manip::Manipulation::Parse("1 1 1 -1 -1.2 0.5");
  Disturbance d = MakeDisturbance(Scenario::kPush, m, 120);
  EXPECT_EQ(d.push_from, 10);
  EXPECT_EQ(d.push_to, 60);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int f = 0; f < 200; ++f) {
    Eigen::Vector2d step = d.TableMotion(f);
    if (f < 10 || f >= 60) {
      EXPECT_EQ(step.norm(), 0.0) << f;
    } else {
      EXPECT_GT(step.norm(), 0.0) << f;
      EXPECT_NEAR(step.normalized().dot(m.d.normalized()), 1.0, 1e-12);
    }
    sum += step;
  }
  EXPECT_NEAR(sum.norm(), 0.03, 1e-12);
}

TEST(Scenario, NoneAndSlipNeverMoveTheTable) {
  manip::Manipulation m = manip::Manipulation::Parse("1 1 nan nan -1 0");
  for (Scenario s : {Scenario::kNone, Scenario::kSlip}) {
    Disturbance d = MakeDisturbance(s, m, 100);
    for (int f = 0; f < 200; ++f) EXPECT_EQ(d.TableMotion(f).norm(), 0.0);
  }
}

TEST(Scenario, SlipLowersOnlyTheTableFriction) {
  sim::Model none = ScenarioModel(Scenario::kNone, sim::Material{});
  sim::Model slip = ScenarioModel(Scenario::kSlip, sim::Material{});
  EXPECT_DOUBLE_EQ(none.table_mu_k, 0.3);
  EXPECT_DOUBLE_EQ(slip.table_mu_k, 0.175);  // the documented default (docs/conventions.md)
  EXPECT_DOUBLE_EQ(slip.cloth_mu_k, none.cloth_mu_k);
}

TEST(Scenario, PerturbationIsSeededSmallAndRigid) {
  Points flat = FlatCloth();
  Points a = PerturbStart(flat, {}, 7, 3), b = PerturbStart(flat, {}, 7, 3);
  Points c = PerturbStart(flat, {}, 7, 4);
  EXPECT_TRUE(a.isApprox(b));
  EXPECT_FALSE(a.isApprox(c));
  const double e = MeanVertexError(flat, a);
  EXPECT_GT(e, 0.0);
  EXPECT_LT(e, 0.1);
  // rigid: distances between vertices are kept
  EXPECT_NEAR((a.row(0) - a.row(1023)).norm(), (flat.row(0) - flat.row(1023)).norm(), 1e-5);
}

}  // namespace
}  // namespace refold::correct
