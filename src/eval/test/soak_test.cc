#include "eval/soak.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include "sim/model.h"

namespace refold::eval {
namespace {

TEST(Soak, RunsEveryMaterialAndScenarioAndReportsClean) {
  SoakOptions o;
  o.manipulations = 12;  // one block per material x scenario
  o.manipulations_per_cloth = 1;
  const SoakReport r = RunSoak(o);
  ASSERT_EQ(r.cases.size(), sim::Material::Names().size() * 3);
  for (const auto& c : r.cases) {
    EXPECT_EQ(c.manipulations, 1) << c.material << " " << c.scenario;
    EXPECT_GT(c.frames, 40) << c.material << " " << c.scenario;
    EXPECT_GT(c.max_strain, 0);
  }
  EXPECT_EQ(r.Manipulations(), 12);
  EXPECT_EQ(r.Nan(), 0);
  EXPECT_EQ(r.Explosions(), 0);
  EXPECT_GT(r.Slowest().slowest_frame_s, 0);
  const nlohmann::json j = r.ToJson();
  EXPECT_EQ(j["manipulations"], 12);
  EXPECT_EQ(j["cases"].size(), r.cases.size());
  EXPECT_NE(r.ToMarkdown().find("| default | push |"), std::string::npos);
}

TEST(Soak, AStrainOverTheBoundIsAnExplosion) {
  SoakOptions o;
  o.manipulations = 1;
  o.explosion_strain = 1e-9;  // the cloth stretches more than this under its own weight
  const SoakReport r = RunSoak(o);
  EXPECT_EQ(r.Explosions(), 1);
  EXPECT_EQ(r.cases[0].failures.size(), 1u);
  EXPECT_NE(r.ToMarkdown().find("stretch strain"), std::string::npos);
}

TEST(Soak, StopsAfterItsCpuTime) {
  SoakOptions o;
  o.manipulations = 10000;
  o.cpu_seconds = 0.2;  // a manipulation takes about 0.3 s of CPU
  const SoakReport r = RunSoak(o);
  EXPECT_GE(r.Manipulations(), 1);
  EXPECT_LT(r.Manipulations(), 100);
  EXPECT_GE(r.cpu_s, 0.2);
}

TEST(Soak, OptionsAreChecked) {
  SoakOptions o;
  o.manipulations = 0;
  EXPECT_THROWS_MESSAGE(RunSoak(o), std::invalid_argument, "--manipulations must be >= 1");
}

}  // namespace
}  // namespace refold::eval
