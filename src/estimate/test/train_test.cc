#include "estimate/train.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "estimate/test/test_shapes.h"

namespace refold::estimate {
namespace {
namespace fs = std::filesystem;

MemoryFrames SyntheticFrames() {
  std::vector<TruthFrame> frames;
  const Eigen::Vector3d none = Eigen::Vector3d::Constant(NAN);
  for (const Points& m : {FlatCloth(), testing::BentCloth(), testing::FoldedCloth(),
                          testing::LiftedCorner(), testing::BentCloth(-0.03, 0.05)}) {
    TruthFrame t;
    t.mesh = m;
    t.grippers = {none, none};
    frames.push_back(t);
  }
  return MemoryFrames(frames);
}

VtmConfig Tiny() {
  VtmConfig c;
  c.preset = "custom";
  c.hidden = {32, 32};
  c.storage = "float32";
  return c;
}

std::string TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("refold_train_test_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  return d.string();
}

TEST(VtmTraining, HandFormedFirstLayerGradientEqualsDenseAutograd) {
  torch::manual_seed(3);
  MemoryFrames frames = SyntheticFrames();
  VtmBatch batch = MakeBatch(frames, {0, 1, 2, 3, 4}, {21, 22, 23, 24, 25}, TrainingInputOptions{});
  const SparseVoxels& v = batch.voxels;
  const int64_t b = v.batch(), h = 7;
  // dense binary input from the sparse one, and a random linear loss on the layer's output
  torch::Tensor x = torch::zeros({b, kVtmInputs}, torch::kFloat64);
  auto off = v.offsets.accessor<int64_t, 1>();
  auto idx = v.indices.accessor<int64_t, 1>();
  for (int64_t s = 0; s < b; ++s) {
    const int64_t end = s + 1 < b ? off[s + 1] : v.indices.size(0);
    for (int64_t j = off[s]; j < end; ++j) x[s][idx[j]] = 1.0;
  }
  torch::Tensor w = torch::randn({kVtmInputs, h}, torch::kFloat64).requires_grad_(true);
  torch::Tensor upstream = torch::randn({b, h}, torch::kFloat64);
  (x.mm(w) * upstream).sum().backward();
  torch::Tensor rows;
  torch::Tensor g = FirstLayerWeightGradient(v, upstream, &rows);
  ASSERT_GT(rows.numel(), 0);
  torch::Tensor dense = torch::zeros({kVtmInputs, h}, torch::kFloat64).index_add_(0, rows, g);
  EXPECT_LT((dense - w.grad()).abs().max().item<double>(), 1e-12);
  EXPECT_EQ(std::get<0>(torch::_unique2(rows)).numel(), rows.numel());  // each occupied row once
}

TEST(VtmTraining, ASignSgdStepLowersTheLossOnAFixedBatch) {
  torch::manual_seed(1);
  VtmNet net(Tiny());
  MemoryFrames frames = SyntheticFrames();
  VtmBatch batch = MakeBatch(frames, {0, 1, 2, 3, 4}, {11, 12, 13, 14, 15}, TrainingInputOptions{});
  EXPECT_EQ(batch.target.size(0), 5);
  EXPECT_EQ(batch.voxels.batch(), 5);
  const double before = EvaluateBatch(net, batch).first;
  const double reported = SignSgdStep(net, batch, 1e-3);
  EXPECT_NEAR(reported, before, 1e-3 * std::abs(before));
  const double after = EvaluateBatch(net, batch).first;
  EXPECT_LT(after, before);
  // and it keeps going down over a few steps
  for (int i = 0; i < 20; ++i) SignSgdStep(net, batch, 1e-3);
  auto [loss, err] = EvaluateBatch(net, batch);
  EXPECT_LT(loss, after);
  EXPECT_GT(err, 0.0);
}

TEST(VtmTraining, TrainsEndToEndAndResumes) {
  MemoryFrames frames = SyntheticFrames();
  VtmTrainOptions o;
  o.net = Tiny();
  o.epochs = 2;
  o.samples_per_epoch = 16;
  o.val_samples = 5;
  o.batch_size = 8;
  o.progress = false;
  const std::string dir = TempDir("e2e");
  VtmTrainSummary s = TrainVtm(frames, frames, dir, o, /*resume=*/false, "synthetic");
  EXPECT_EQ(s.epochs_done, 2);
  EXPECT_EQ(s.steps, 4);
  EXPECT_GE(s.best_epoch, 1);
  EXPECT_NO_THROW(VtmModel::Load(dir));
  // a second run without --resume would overwrite the checkpoint: refused
  EXPECT_THROW(TrainVtm(frames, frames, dir, o, false), InputError);
  // other options: refused
  VtmTrainOptions other = o;
  other.lr *= 2;
  EXPECT_THROW(TrainVtm(frames, frames, dir, other, true), InputError);
  // resume to 3 epochs runs exactly one more
  o.epochs = 3;
  VtmTrainSummary r = TrainVtm(frames, frames, dir, o, true, "synthetic");
  EXPECT_TRUE(r.resumed);
  EXPECT_EQ(r.epochs_this_run, 1);
  EXPECT_EQ(r.epochs_done, 3);
  EXPECT_EQ(r.steps, 6);
  std::ifstream log(dir + "/log.csv");
  std::string line;
  int lines = 0;
  while (std::getline(log, line)) ++lines;
  EXPECT_EQ(lines, 4);  // header + 3 epochs
  fs::remove_all(dir);
}

TEST(VtmTraining, OptionsAreValidated) {
  VtmTrainOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.batch_size = 0;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  o = VtmTrainOptions{};
  o.lr_decay = 1.5;
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace refold::estimate
