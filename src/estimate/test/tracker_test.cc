#include "estimate/tracker.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <cmath>

#include "core/error.h"
#include "core/metrics.h"
#include "core/rng.h"
#include "core/symmetry.h"
#include "estimate/test/test_shapes.h"

namespace refold::estimate {
namespace {

Points RotateZ(const Points& p, double angle, double tx, double ty) {
  Points r = p;
  const float c = static_cast<float>(std::cos(angle)), s = static_cast<float>(std::sin(angle));
  r.col(0) = c * p.col(0) - s * p.col(1);
  r.col(1) = s * p.col(0) + c * p.col(1);
  r.col(0).array() += static_cast<float>(tx);
  r.col(1).array() += static_cast<float>(ty);
  return r;
}

// The "net" of a frame: the truth in its VtM frame, arbitrarily relabeled, with noise.
GaussianMesh FakeNet(const Points& truth_world, NormFrame* frame, int k, uint64_t seed) {
  *frame = VtmFrame(truth_world);
  GaussianMesh e = testing::NoisyEstimate(frame->ToNormalized(truth_world), 0.01, 0.05, 0.2, seed);
  return {ApplySymmetry(e.mu, k), ApplySymmetry(e.sigma, k)};
}

struct RotatedSequenceResult {
  int frames = 0, labels_kept = 0;
  double max_error = 0;
};

RotatedSequenceResult RunRotatedSequence(const Points& shape, const TrackerOptions& options,
                                         double degrees_per_frame = 4.0) {
  Tracker tracker(options);
  tracker.Reset(shape);  // the known initial state fixes the labeling
  Rng rng(11);
  RotatedSequenceResult out;
  const int frames = static_cast<int>(std::lround(360.0 / degrees_per_frame));
  for (int f = 0; f <= frames; ++f) {  // a full turn, drifting sideways
    const Points truth = RotateZ(shape, f * degrees_per_frame * M_PI / 180.0, 0.0004 * f, -0.0002 * f);
    NormFrame frame;
    const int k = static_cast<int>(rng.Below(kSymmetries));
    TrackResult r = tracker.Update(FakeNet(truth, &frame, k, 100 + f), frame);
    ++out.frames;
    int best = -1;
    MinSymmetryVertexError(truth, r.mesh_world, &best);
    if (best == 0) ++out.labels_kept;
    out.max_error = std::max(out.max_error, MeanVertexError(truth, r.mesh_world));
  }
  return out;
}

TEST(Tracker, KeepsLabelsThroughARotatedSequence) {
  for (const Points& shape : {testing::FoldedCloth(), FlatCloth()}) {
    for (double degrees : {1.0, 4.0}) {
      RotatedSequenceResult r = RunRotatedSequence(shape, TrackerOptions{}, degrees);
      EXPECT_EQ(r.labels_kept, r.frames);
      EXPECT_LT(r.max_error, 0.015);  // cloth lengths, in the tracker's (= the truth's) labeling
    }
  }
  // without alignment, the random relabelings of the net come through
  TrackerOptions off;
  off.align = false;
  RotatedSequenceResult r = RunRotatedSequence(testing::FoldedCloth(), off);
  EXPECT_LT(r.labels_kept, r.frames / 2);
}

TEST(Tracker, WarmStartsOnlyBelowTheRestartDistance) {
  Tracker tracker;
  const Points shape = testing::LiftedCorner();
  NormFrame frame;
  TrackResult r0 = tracker.Update(FakeNet(shape, &frame, 0, 1), frame);
  EXPECT_FALSE(r0.warm_started);
  EXPECT_LT(r0.previous_distance, 0.0);
  TrackResult r1 = tracker.Update(FakeNet(shape, &frame, 0, 2), frame);
  EXPECT_TRUE(r1.warm_started);
  EXPECT_LT(r1.previous_distance, 0.1);
  // a jump of 0.2 cloth lengths (every vertex moves): start again from mu
  Points moved = shape;
  moved.col(2).array() += 0.2f * 0.24f;
  TrackResult r2 = tracker.Update(FakeNet(moved, &frame, 0, 3), frame);
  EXPECT_FALSE(r2.warm_started);
  EXPECT_GT(r2.previous_distance, 0.1);
}

// The second frame's refinement loss: a flat cloth, then the lifted corner (near enough to
// warm-start from the flat result).
double SecondFrameLoss(const TrackerOptions& options, bool* warm, bool* cold_chosen) {
  Tracker tracker(options);
  NormFrame frame;
  tracker.Update(FakeNet(FlatCloth(), &frame, 0, 1), frame);
  TrackResult r = tracker.Update(FakeNet(testing::LiftedCorner(), &frame, 0, 2), frame);
  *warm = r.warm_started;
  *cold_chosen = r.cold_start_chosen;
  return r.refine.final_loss;
}

TEST(Tracker, AWarmStartKeepsTheLowerLossOfItsRefinementAndOneFromMu) {
  TrackerOptions warm_only, cold_only, both;
  warm_only.cold_start_too = false;
  cold_only.restart_distance = 0;
  bool warm = false, chosen = false;
  const double w = SecondFrameLoss(warm_only, &warm, &chosen);
  ASSERT_TRUE(warm);
  EXPECT_FALSE(chosen);
  const double c = SecondFrameLoss(cold_only, &warm, &chosen);
  ASSERT_FALSE(warm);
  const double b = SecondFrameLoss(both, &warm, &chosen);
  EXPECT_TRUE(warm);
  EXPECT_DOUBLE_EQ(b, std::min(w, c));
  EXPECT_EQ(chosen, c < w);
}

TEST(Tracker, GripperHintsPickTheLabeling) {
  // the flat cloth is fully symmetric: only the gripper at vertex 0 tells the labelings apart
  const Points flat = FlatCloth();
  for (int k = 0; k < kSymmetries; ++k) {
    Tracker tracker;
    NormFrame frame;
    GaussianMesh e = FakeNet(flat, &frame, k, 20 + k);
    GripperHint h;
    h.vertex = 0;
    h.position = flat.row(0).cast<double>().transpose();
    GripperHint h2;
    h2.vertex = 31;
    h2.position = flat.row(31).cast<double>().transpose();
    TrackResult r = tracker.Update(e, frame, {h, h2});
    EXPECT_LT(MeanVertexError(flat, r.mesh_world), 0.01) << "k=" << k;
  }
}

TEST(Tracker, RejectsBadHintsAndOptions) {
  Tracker tracker;
  NormFrame frame;
  GaussianMesh e = FakeNet(FlatCloth(), &frame, 0, 1);
  GripperHint h;
  h.vertex = 1024;
  EXPECT_THROWS_MESSAGE(tracker.Update(e, frame, {h}), InputError,
                        "gripper hint: vertex index 1024 is outside [0, 1024)");
  TrackerOptions o;
  o.restart_distance = -1;
  EXPECT_THROWS_MESSAGE(Tracker{o}, std::invalid_argument,
                        "TrackerOptions.restart_distance must be >= 0");
}

}  // namespace
}  // namespace refold::estimate
