#include "estimate/train.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/test/expect_throws_message.h"
#include "estimate/estimator.h"
#include "nn/checkpoint.h"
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

// Joined frame sets index their parts one after another.
TEST(JoinedFrames, IndexesThePartsOneAfterAnother) {
  const MemoryFrames a = SyntheticFrames(), b = SyntheticFrames();
  const MemoryFrames empty(std::vector<TruthFrame>{});
  const JoinedFrames joined({&a, &empty, &b});
  ASSERT_EQ(joined.size(), a.size() + b.size());
  for (long i = 0; i < joined.size(); ++i) {
    const TruthFrame want = i < a.size() ? a.Get(i) : b.Get(i - a.size());
    EXPECT_EQ(joined.Get(i).mesh, want.mesh) << i;
  }
  EXPECT_THROW(joined.Get(joined.size()), std::out_of_range);
  EXPECT_THROW(joined.Get(-1), std::out_of_range);
  EXPECT_THROWS_MESSAGE(JoinedFrames({&a, nullptr}), std::invalid_argument,
                        "JoinedFrames: a part is null");
}

VtmConfig Tiny() {
  VtmConfig c;
  c.preset = "custom";
  c.hidden = {32, 32};
  c.storage = "float32";
  return c;
}

// A run small enough for a test: the tiny net, batches of 8, 5 validation frames, no progress.
VtmTrainOptions SmallRun(int epochs, long samples_per_epoch) {
  VtmTrainOptions o;
  o.net = Tiny();
  o.epochs = epochs;
  o.samples_per_epoch = samples_per_epoch;
  o.val_samples = 5;
  o.batch_size = 8;
  o.progress = false;
  return o;
}

std::string TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("refold_train_test_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  return d.string();
}

TEST(VtmTraining, HandFormedFirstLayerGradientEqualsDenseAutograd) {
  torch::manual_seed(3);
  MemoryFrames frames = SyntheticFrames();
  VtmBatch batch =
      MakeBatch(frames, {0, 1, 2, 3, 4}, {21, 22, 23, 24, 25}, perception::TrainingInputOptions{});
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
  VtmBatch batch =
      MakeBatch(frames, {0, 1, 2, 3, 4}, {11, 12, 13, 14, 15}, perception::TrainingInputOptions{});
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
  VtmTrainOptions o = SmallRun(2, 16);
  const std::string dir = TempDir("e2e");
  VtmTrainSummary s = TrainVtm(frames, frames, dir, o, /*resume=*/false, "synthetic");
  EXPECT_EQ(s.epochs_done, 2);
  EXPECT_EQ(s.steps, 4);
  EXPECT_GE(s.best_epoch, 1);
  EXPECT_NO_THROW(VtmModel::Load(dir));
  // a second run without --resume would overwrite the checkpoint: refused
  EXPECT_THROWS_MESSAGE(TrainVtm(frames, frames, dir, o, false), InputError,
                        "already holds a training checkpoint: pass --resume");
  // other options: refused
  VtmTrainOptions other = o;
  other.lr *= 2;
  EXPECT_THROWS_MESSAGE(TrainVtm(frames, frames, dir, other, true), InputError,
                        "the checkpoint was trained with other options");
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

// Adam's first step from zero moments moves every parameter by -lr * g / (|g| + eps): the lazy
// first layer must equal torch's dense Adam on the dense formulation, whose unoccupied rows have
// a zero gradient and so do not move either.
TEST(VtmTraining, TheFirstAdamStepsEqualTorchAdamOnTheDenseNet) {
  torch::manual_seed(5);
  VtmNet lazy(Tiny());
  VtmNet dense(Tiny());
  {
    torch::NoGradGuard no_grad;
    auto src = lazy->named_parameters();
    for (auto& p : dense->named_parameters()) p.value().copy_(src[p.key()]);
  }
  MemoryFrames frames = SyntheticFrames();
  VtmBatch batch =
      MakeBatch(frames, {0, 1, 2, 3, 4}, {31, 32, 33, 34, 35}, perception::TrainingInputOptions{});
  // the dense input of the same batch
  torch::Tensor x = torch::zeros({batch.voxels.batch(), kVtmInputs});
  {
    auto off = batch.voxels.offsets.accessor<int64_t, 1>();
    auto idx = batch.voxels.indices.accessor<int64_t, 1>();
    const int64_t b = batch.voxels.batch();
    for (int64_t s = 0; s < b; ++s) {
      const int64_t end = s + 1 < b ? off[s + 1] : batch.voxels.indices.size(0);
      for (int64_t j = off[s]; j < end; ++j) x[s][idx[j]] = 1.0;
    }
  }
  VtmAdamState state(lazy);
  torch::optim::Adam adam(dense->parameters(), torch::optim::AdamOptions(1e-3).eps(1e-8));
  for (int step = 0; step < 3; ++step) {  // the same batch: the same rows are occupied each step
    AdamStep(lazy, state, batch, 1e-3, 0.5);
    adam.zero_grad();
    torch::Tensor loss = MinLabelingNll(dense->ForwardDense(x), batch.target, nullptr, 0.5).mean();
    loss.backward();
    adam.step();
  }
  auto a = lazy->named_parameters();
  for (auto& p : dense->named_parameters()) {
    // 1 % of one step: float sums in another order move parameters with gradients near eps
    EXPECT_LT((a[p.key()] - p.value()).abs().max().item<double>(), 1e-5) << p.key();
  }
  EXPECT_EQ(state->step.item<int64_t>(), 3);
}

// Adam's first step moves every parameter by about lr (g / |g|); the hint weight by
// hint_lr_scale times that.
TEST(VtmTraining, TheHintWeightLearnsAtItsOwnRate) {
  VtmConfig c = Tiny();
  c.hint_inputs = true;
  MemoryFrames frames = SyntheticFrames();
  VtmBatch batch =
      MakeBatch(frames, {0, 1, 2, 3}, {41, 42, 43, 44}, perception::TrainingInputOptions{});
  batch.voxels.hints = torch::ones({4, perception::kVtmHints});
  double moved[2];
  for (int k = 0; k < 2; ++k) {
    torch::manual_seed(6);
    VtmNet net(c);
    VtmAdamState state(net);
    AdamStep(net, state, batch, 1e-4, 0.5, nullptr, k == 0 ? 1.0 : 50.0);
    moved[k] = net->hint_weight.abs().max().item<double>();
  }
  EXPECT_NEAR(moved[0], 1e-4, 1e-6);
  EXPECT_NEAR(moved[1], 50e-4, 5e-5);
}

// The hint weight's gradient is formed by hand from the first layer's output gradient, like the
// bias's: it must equal autograd through the dense net with the same hints.
TEST(VtmTraining, HintWeightGradientEqualsDenseAutograd) {
  torch::manual_seed(4);
  VtmConfig c = Tiny();
  c.hint_inputs = true;
  VtmNet net(c);
  {
    torch::NoGradGuard no_grad;
    net->hint_weight.normal_(0, 0.1);  // away from its zero start, so every path matters
  }
  MemoryFrames frames = SyntheticFrames();
  VtmBatch batch =
      MakeBatch(frames, {0, 1, 2, 3}, {31, 32, 33, 34}, perception::TrainingInputOptions{});
  batch.voxels.hints = torch::randn({4, perception::kVtmHints});
  torch::Tensor rows, row_grad;
  VtmLossAndGradients(net, batch, 0.5, &rows, &row_grad, nullptr);
  const torch::Tensor by_hand = net->hint_weight.grad().clone();
  // the dense input from the sparse indices
  torch::Tensor x = torch::zeros({4, kVtmInputs});
  auto off = batch.voxels.offsets.accessor<int64_t, 1>();
  auto idx = batch.voxels.indices.accessor<int64_t, 1>();
  for (int64_t b = 0; b < 4; ++b) {
    const int64_t end = b + 1 < 4 ? off[b + 1] : batch.voxels.indices.size(0);
    for (int64_t j = off[b]; j < end; ++j) x[b][idx[j]] = 1;
  }
  net->zero_grad();
  MinLabelingNll(net->ForwardDense(x, batch.voxels.hints), batch.target, nullptr, 0.5)
      .mean()
      .backward();
  const torch::Tensor ref = net->hint_weight.grad();
  EXPECT_GT(ref.abs().max().item<double>(), 0);
  EXPECT_LT((by_hand - ref).abs().max().item<double>(), 1e-5 * ref.abs().max().item<double>());
}

// What the net is trained on and what the estimator gives it at run time must agree: the same
// clean cloud (no augmentation, every vertex visible) gives the same hints both ways.
TEST(VtmTraining, TrainingAndRunTimeHintsAgree) {
  Points mesh = testing::LiftedCorner();
  mesh.col(0).array() += 0.05f;
  const int held = 1023;
  const Eigen::Vector3d gripper = mesh.row(held).cast<double>().transpose();
  perception::TrainingInputOptions o;
  o.occlusion = false;
  o.duplicates = 1;
  o.noise_std = 0;
  o.mirror_probability = 0;
  o.rotation_max_deg = 0;
  o.tilt_max_deg = 0;
  o.z_shift_max = 0;
  o.canonical_heading = true;
  o.heading_jitter_deg = 0;
  const perception::TrainingInput t =
      perception::SynthesizeTrainingInput(mesh, {gripper, Eigen::Vector3d::Constant(NAN)}, 5, o);
  const perception::VtmHints trained = t.Hints({held, -1});
  const perception::VoxelInput in = perception::MakeVoxelInput(mesh, /*canonical_heading=*/true);
  const perception::VtmHints run = HintsInGrid(in.frame, in.heading, {{held, gripper}});
  for (int k = 0; k < perception::kVtmHints; ++k)
    EXPECT_NEAR(trained[k], run[k], 1e-5) << "hint " << k;
  EXPECT_EQ(run[2], 1);
  EXPECT_EQ(run[8], 0);  // the second hand is free
}

// Hint inputs added to a model without them start at zero: the net computes what the model did.
TEST(VtmTraining, HintInputsAddedByInitChangeNothingAtFirst) {
  MemoryFrames frames = SyntheticFrames();
  VtmTrainOptions o = SmallRun(1, 8);
  const std::string plain = TempDir("plain"), hinted = TempDir("hinted");
  TrainVtm(frames, frames, plain, o, false, "synthetic");
  VtmModel from = VtmModel::Load(plain);
  VtmConfig c = o.net;
  c.hint_inputs = true;
  VtmNet net(c);
  auto dst = net->named_parameters();
  {
    torch::NoGradGuard no_grad;
    for (const auto& p : from.net()->named_parameters()) dst[p.key()].copy_(p.value());
  }
  VtmModel with(net);
  const perception::TrainingInput t =
      perception::SynthesizeTrainingInput(testing::FoldedCloth(), {}, 9, {});
  perception::VtmHints h{};
  h.fill(0.7f);
  EXPECT_LT((with.Predict(t.voxels, &h).mu - from.Predict(t.voxels).mu).cwiseAbs().maxCoeff(), 1e-6);
  // through --init: training starts from the plain model's weights, the hint weight at zero
  VtmTrainOptions init = o;
  init.net = c;
  init.init_from = plain;
  init.lr = 1e-12;  // steps that move nothing measurable
  init.lr_min = 0;
  init.warmup_steps = 0;
  TrainVtm(frames, frames, hinted, init, false, "synthetic");
  VtmModel trained = VtmModel::Load(hinted);
  EXPECT_TRUE(trained.config().hint_inputs);
  EXPECT_LT(trained.net()->hint_weight.abs().max().item<double>(), 1e-9);
  EXPECT_LT((trained.Predict(t.voxels, &h).mu - from.Predict(t.voxels).mu).cwiseAbs().maxCoeff(), 1e-4);
  // the other way round is refused: a hinted model cannot start a net without hints
  VtmTrainOptions back = o;
  back.init_from = hinted;
  EXPECT_THROWS_MESSAGE(TrainVtm(frames, frames, TempDir("back"), back, false, "synthetic"),
                        InputError, "is not the one being trained");
  fs::remove_all(plain);
  fs::remove_all(hinted);
}

TEST(VtmTraining, BetaNllWeightsEachTermBySigmaHeldConstant) {
  torch::manual_seed(2);
  VtmOutput out;
  out.mu = torch::randn({2, kVertices, 3}, torch::kFloat64).requires_grad_(true);
  out.sigma = (torch::rand({2, kVertices, 3}, torch::kFloat64) + 0.1).requires_grad_(true);
  torch::Tensor target = torch::randn({2, kVertices, 3}, torch::kFloat64);
  // by hand, labeling 0 (the identity): 1/2 sum sigma^b [(t - mu)^2 / sigma + ln sigma]
  const double beta = 0.5;
  torch::Tensor w = out.sigma.detach().pow(beta);
  torch::Tensor expect =
      0.5 * (w * ((target - out.mu).pow(2) / out.sigma + out.sigma.log())).sum({1, 2});
  torch::Tensor got = LabelingNll(out, target, beta).select(1, 0);
  EXPECT_LT((got - expect).abs().max().item<double>(), 1e-9);
  // the gradient with respect to mu is sigma^beta times the plain NLL's
  got.sum().backward();
  torch::Tensor g_beta = out.mu.grad().clone();
  out.mu.grad().zero_();
  LabelingNll(out, target, 0).select(1, 0).sum().backward();
  EXPECT_LT((g_beta - w * out.mu.grad()).abs().max().item<double>(), 1e-9);
}

TEST(VtmTraining, CosineScheduleWarmsUpThenFallsToTheFloor) {
  VtmTrainOptions o;
  o.schedule = LrSchedule::kCosine;
  o.lr = 1e-3;
  o.lr_min = 1e-5;
  o.warmup_steps = 10;
  EXPECT_NEAR(ScheduledLr(o, 0, 0, 110), 1e-4, 1e-12);
  EXPECT_NEAR(ScheduledLr(o, 0, 9, 110), 1e-3, 1e-12);
  EXPECT_NEAR(ScheduledLr(o, 0, 10, 110), 1e-3, 1e-12);
  EXPECT_NEAR(ScheduledLr(o, 0, 59, 110), 0.5 * (1e-3 + 1e-5), 1e-5);
  EXPECT_NEAR(ScheduledLr(o, 0, 109, 110), 1e-5, 1e-12);
  o.schedule = LrSchedule::kExponential;
  EXPECT_NEAR(ScheduledLr(o, 2, 0, 110), 1e-3 * 0.81, 1e-12);
}

// The last checkpoints of two runs of net `config` hold the same weights, bit for bit.
void ExpectSameCheckpointWeights(const VtmConfig& config, const std::string& run_a,
                                 const std::string& run_b) {
  VtmNet a(config), b(config);
  nn::LoadModuleArchive(run_a + "/checkpoint/model.pt", *a);
  nn::LoadModuleArchive(run_b + "/checkpoint/model.pt", *b);
  auto pb = b->named_parameters();
  for (auto& p : a->named_parameters()) {
    EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  }
}

TEST(VtmTraining, ConvEncoderTrainsByAdamAndResumesExactly) {
  MemoryFrames frames = SyntheticFrames();
  VtmTrainOptions o = SmallRun(3, 16);
  o.net.encoder = "conv";
  o.net.conv_channels = {4, 8};
  o.optimizer = VtmOptimizer::kAdam;
  o.lr = 1e-3;
  // the steps lower the loss on a fixed batch
  torch::manual_seed(2);
  VtmNet net(o.net);
  VtmAdamState adam(net);
  VtmBatch batch = MakeBatch(frames, {0, 1, 2, 3, 4}, {21, 22, 23, 24, 25}, o.input);
  const double before = EvaluateBatch(net, batch).first;
  for (int i = 0; i < 20; ++i) AdamStep(net, adam, batch, 1e-3);
  EXPECT_LT(EvaluateBatch(net, batch).first, before);
  // and a stopped run resumed equals a straight one
  const std::string straight = TempDir("conv_straight"), resumed = TempDir("conv_resumed");
  TrainVtm(frames, frames, straight, o, false);
  VtmTrainOptions part = o;
  part.stop_after_epochs = 2;
  TrainVtm(frames, frames, resumed, part, false);
  TrainVtm(frames, frames, resumed, o, true);
  ExpectSameCheckpointWeights(o.net, straight, resumed);
  fs::remove_all(resumed);
  fs::remove_all(straight);
}

TEST(VtmTraining, AdamRunResumesExactly) {
  MemoryFrames frames = SyntheticFrames();
  VtmTrainOptions o = SmallRun(3, 16);
  o.net.canonical_heading = true;
  o.input.canonical_heading = true;
  o.input.keep_footprint = true;
  o.optimizer = VtmOptimizer::kAdam;
  o.schedule = LrSchedule::kCosine;
  o.lr = 1e-3;
  o.warmup_steps = 2;
  o.beta_nll = 0.5;
  const std::string straight = TempDir("adam_straight"), resumed = TempDir("adam_resumed");
  TrainVtm(frames, frames, straight, o, false);
  VtmTrainOptions part = o;
  part.stop_after_epochs = 2;  // as if the run had been stopped after epoch 2
  EXPECT_EQ(TrainVtm(frames, frames, resumed, part, false).epochs_done, 2);
  // the cosine's length is fixed by the epochs: a resume to another count is refused
  VtmTrainOptions longer = o;
  longer.epochs = 4;
  EXPECT_THROWS_MESSAGE(TrainVtm(frames, frames, resumed, longer, true), InputError,
                        "the checkpoint was trained with other options");
  VtmTrainSummary r = TrainVtm(frames, frames, resumed, o, true);
  EXPECT_EQ(r.epochs_this_run, 1);
  ExpectSameCheckpointWeights(o.net, straight, resumed);
  fs::remove_all(resumed);
  fs::remove_all(straight);
}

TEST(VtmTraining, OptionsAreValidated) {
  VtmTrainOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.batch_size = 0;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "VtmTrainOptions.batch_size must be >= 1");
  o = VtmTrainOptions{};
  o.lr_decay = 1.5;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "VtmTrainOptions.lr_decay must be in (0, 1]");
  o = VtmTrainOptions{};
  o.hint_lr_scale = 0;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "VtmTrainOptions.hint_lr_scale must be in (0, 1e4]");
}

}  // namespace
}  // namespace refold::estimate
