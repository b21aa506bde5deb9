#include <gtest/gtest.h>

#include <stdexcept>

#include "core/test/expect_throws_message.h"
#include "eval/fold.h"

namespace refold::eval {
namespace {

// Every described field of the optimizer's options reaches the settings, each solver's under
// its own name, with the value it holds: the logs and the reports are written from it.
TEST(FoldSettings, CarriesEachSolversOwnOptions) {
  FoldOptions o;
  o.optimizer.adam.learning_rate = 2e-3;
  o.optimizer.cem.population = 17;
  o.optimizer.gauss_newton.one_step = true;
  o.optimizer.max_total_release_shift = 0.3;
  const nlohmann::json j = FoldSettings(o);
  EXPECT_EQ(j["adam"]["learning_rate"], 2e-3);
  EXPECT_EQ(j["adam"]["max_iterations"], 40);
  EXPECT_EQ(j["cem"]["population"], 17);
  EXPECT_EQ(j["cem"]["iterations"], 6);
  EXPECT_EQ(j["gauss_newton"]["one_step"], true);
  EXPECT_EQ(j["gauss_newton"]["max_iterations"], 5);
  EXPECT_EQ(j["max_total_release_shift"], 0.3);
  EXPECT_EQ(j["adam"].size(), 5u);
  EXPECT_EQ(j["cem"].size(), 6u);
  EXPECT_EQ(j["gauss_newton"].size(), 4u);
  EXPECT_EQ(j["fit_accept_ratio"], estimate::PointFitOptions{}.accept_ratio);
}

// Each solver's options check their own fields and name their struct.
TEST(FoldSettings, EachSolversOptionsNameTheirOwnField) {
  correct::OptimizerOptions o;
  o.cem.elites = 50;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "CemOptions.elites must be in [1, population]");
  o = {};
  o.adam.beta2 = 1;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument, "AdamOptions.beta2 must be in [0, 1)");
  o = {};
  o.gauss_newton.max_iterations = -1;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "GaussNewtonOptions.max_iterations must be >= 0");
  o = {};
  o.loss_threshold = 0;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "OptimizerOptions.loss_threshold must be finite and > 0");
}

}  // namespace
}  // namespace refold::eval
