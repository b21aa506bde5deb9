#include "estimate/heading_sweep.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>

#include "core/test/expect_throws_message.h"
#include "estimate/test/test_shapes.h"

namespace refold::estimate {
namespace {

TEST(HeadingSweep, TurnsThroughAQuarterTurn) {
  VtmConfig c = VtmConfig::FromPreset("tiny");
  torch::manual_seed(1);
  Estimator est{VtmModel(VtmNet(c))};
  auto sweep = HeadingSweep(est, FlatCloth(), 15);
  ASSERT_EQ(sweep.size(), 6u);
  for (size_t k = 0; k < sweep.size(); ++k) {
    EXPECT_DOUBLE_EQ(sweep[k].turn_deg, 15.0 * k);
    // the RMS radius of n x n evenly spaced points over a unit square: sqrt((n + 1) / (6 (n - 1)))
    EXPECT_NEAR(sweep[k].truth_radius, std::sqrt(33.0 / 186.0), 1e-4);
    EXPECT_GT(sweep[k].mu_error, 0.0);
  }
  EXPECT_THROWS_MESSAGE(HeadingSweep(est, FlatCloth(), 0), std::invalid_argument,
                        "HeadingSweep: step_deg must be in (0, 90]");
}

// The committed VtM sees the flat cloth and a half fold alike at every turn: no labeling seam.
// The flat cloth, which starts every manipulation, is also estimated well at every turn (worst
// under 2x the median). The tight analytic half fold (its flap lies exactly on the base, which
// voxels cannot tell apart) only alike: a seam would show at the labelings' boundaries, 0 and
// 45 degrees, so those two stay under 2.5x the median, and no turn goes past 0.25. Measured:
// the committed net (the VtM's fifth run) 0.072-0.216 (median 0.081; 0.103 at 0 degrees, 1.3x
// the median, 0.089 at 45; its worst turns 15-35 degrees, up to 2.7x), its fourth run
// 0.063-0.134 (median 0.067; 0.134 at 0, 2.0x, 0.071 at 45), its third 0.061-0.211 (median
// 0.077; 0.130 at 0, its worst turns 25 and 35 degrees, 2.7x), its second 0.074-0.196 (2.2x),
// its first 0.093-0.204 (1.8x). The dataset's folds show no seam (docs/results/estimation.md, "Seam
// sweep": a test-split half fold within 1.07x of its median at every turn).
TEST(HeadingSweep, TheCommittedNetHasNoLabelingSeam) {
  const char* root = std::getenv("REFOLD_SOURCE_DIR");
  ASSERT_NE(root, nullptr);
  Estimator est = Estimator::Load(std::string(root) + "/models/vtm");
  auto flat = HeadingSweep(est, FlatCloth(), 5);
  ASSERT_EQ(flat.size(), 18u);
  EXPECT_LE(WorstOverMedian(flat), 2.0);
  for (const auto& p : flat) {
    EXPECT_LT(p.mu_error, 0.03) << p.turn_deg << " degrees";
    EXPECT_NEAR(p.mu_radius, p.truth_radius, 0.02) << p.turn_deg << " degrees";
  }
  auto folded = HeadingSweep(est, testing::FoldedCloth(0.0, 0.01), 5);
  std::string errors;  // each turn's error, in the failure message
  for (const auto& p : folded) {
    errors += std::to_string(static_cast<int>(p.turn_deg)) + ": " + std::to_string(p.mu_error);
    errors += " ";
  }
  std::vector<double> e;
  for (const auto& p : folded) e.push_back(p.mu_error);
  std::sort(e.begin(), e.end());
  const double median = 0.5 * (e[e.size() / 2 - 1] + e[e.size() / 2]);  // 18 turns
  for (const auto& p : folded) {
    EXPECT_LT(p.mu_error, 0.25) << p.turn_deg << " degrees; " << errors;
    if (p.turn_deg == 0 || p.turn_deg == 45) {
      EXPECT_LT(p.mu_error, 2.5 * median) << p.turn_deg << " degrees; " << errors;
    }
  }
}

}  // namespace
}  // namespace refold::estimate
