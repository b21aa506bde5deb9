#include "estimate/train.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <deque>
#include <filesystem>
#include <future>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/symmetry.h"
#include "data/store.h"
#include "nn/checkpoint.h"
#include "nn/threading.h"
#include "nn/training.h"

namespace refold::estimate {
namespace fs = std::filesystem;

DatasetFrames::DatasetFrames(std::shared_ptr<const data::Dataset> dataset, const std::string& split,
                             bool first_step_only, int every, int max_sequences)
    : dataset_(std::move(dataset)) {
  if (every < 1) throw std::invalid_argument("DatasetFrames: every must be >= 1");
  std::vector<int> ids = dataset_->Split(split);
  if (max_sequences >= 0 && static_cast<int>(ids.size()) > max_sequences) ids.resize(max_sequences);
  for (int seq : ids) {
    auto h = dataset_->Header(seq);
    const int frames = h->frames();
    int first_end = -1;
    if (!h->spans.empty()) first_end = h->spans[0][1];
    for (int f = 0; f < frames; f += every) {
      const bool first = f <= first_end;
      if (first_step_only && !first) continue;
      index_.push_back({seq, f, first});
    }
  }
}

TruthFrame DatasetFrames::Get(long i) const {
  const Entry& e = index_.at(i);
  TruthFrame t;
  t.mesh = dataset_->Frame(e.seq, e.frame);
  auto h = dataset_->Header(e.seq);
  for (int hand = 0; hand < 2; ++hand) {
    const float* p = h->hands.data() + (static_cast<size_t>(e.frame) * 2 + hand) * 3;
    t.grippers.emplace_back(p[0], p[1], p[2]);
    t.grasped[hand] = h->grasped[static_cast<size_t>(e.frame) * 2 + hand];
  }
  t.sequence = e.seq;
  t.frame = e.frame;
  t.first_step = e.first;
  return t;
}

JoinedFrames::JoinedFrames(std::vector<const FrameSet*> parts) : parts_(std::move(parts)) {
  for (const FrameSet* part : parts_) {
    if (part == nullptr) throw std::invalid_argument("JoinedFrames: a part is null");
    starts_.push_back(total_);
    total_ += part->size();
  }
}

TruthFrame JoinedFrames::Get(long i) const {
  if (i < 0 || i >= total_) throw std::out_of_range("JoinedFrames: frame out of range");
  const size_t k =
      static_cast<size_t>(std::upper_bound(starts_.begin(), starts_.end(), i) - starts_.begin()) - 1;
  return parts_[k]->Get(i - starts_[k]);
}

void VtmTrainOptions::Validate() const {
  net.Validate();
  auto fail = [](const std::string& m) { throw std::invalid_argument("VtmTrainOptions." + m); };
  if (epochs < 1) fail("epochs must be >= 1");
  if (stop_after_epochs < 0) fail("stop_after_epochs must be >= 0");
  if (samples_per_epoch < 1) fail("samples_per_epoch must be >= 1");
  if (val_samples < 1) fail("val_samples must be >= 1");
  if (batch_size < 1) fail("batch_size must be >= 1");
  if (!(lr > 0) || !std::isfinite(lr)) fail("lr must be finite and > 0");
  if (!(lr_decay > 0 && lr_decay <= 1)) fail("lr_decay must be in (0, 1]");
  if (!(lr_min >= 0) || !std::isfinite(lr_min)) fail("lr_min must be finite and >= 0");
  if (warmup_steps < 0) fail("warmup_steps must be >= 0");
  if (!(beta_nll >= 0 && beta_nll <= 1)) fail("beta_nll must be in [0, 1]");
  if (!(hint_lr_scale > 0 && hint_lr_scale <= 1e4)) fail("hint_lr_scale must be in (0, 1e4]");
  if (input.canonical_heading != net.canonical_heading)
    fail("input.canonical_heading must equal net.canonical_heading");
  if (workers < 0 || workers > 16) fail("workers must be in [0, 16]");
  input.Validate();
}

nlohmann::json VtmTrainOptions::ToJson() const {
  nlohmann::json j = {{"net", net.ToJson()},
          {"samples_per_epoch", samples_per_epoch},
          {"val_samples", val_samples},
          {"batch_size", batch_size},
          {"lr", lr},
          {"lr_decay", lr_decay},
          {"lr_min", lr_min},
          {"optimizer", optimizer == VtmOptimizer::kAdam ? "adam" : "signsgd"},
          {"schedule", schedule == LrSchedule::kCosine ? "cosine" : "exponential"},
          {"warmup_steps", warmup_steps},
          {"beta_nll", beta_nll},
          {"seed", seed},
          {"input",
           {{"occlusion", input.occlusion},
            {"duplicates", input.duplicates},
            {"noise_std", input.noise_std},
            {"mirror_probability", input.mirror_probability},
            {"rotation_max_deg", input.rotation_max_deg},
            {"tilt_max_deg", input.tilt_max_deg},
            {"z_shift_max", input.z_shift_max},
            {"keep_footprint", input.keep_footprint},
            {"canonical_heading", input.canonical_heading},
            {"heading_jitter_deg", input.heading_jitter_deg}}}};
  if (!init_from.empty()) j["init_from"] = init_from;
  if (hint_lr_scale != 1) j["hint_lr_scale"] = hint_lr_scale;  // absent: 1 (older runs resume)
  // the cosine's length is the whole run: a resume must keep it
  if (schedule == LrSchedule::kCosine) j["epochs"] = epochs;
  return j;
}

VtmBatch MakeBatch(const FrameSet& frames, const std::vector<long>& ids,
                   const std::vector<uint64_t>& seeds,
                   const perception::TrainingInputOptions& options) {
  std::vector<perception::TrainingInput> inputs;
  std::vector<perception::VtmHints> hints;
  inputs.reserve(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    const TruthFrame t = frames.Get(ids[i]);
    inputs.push_back(perception::SynthesizeTrainingInput(t.mesh, t.grippers, seeds[i], options));
    hints.push_back(inputs.back().Hints(t.grasped));
  }
  std::vector<const VoxelGrid*> grids;
  for (const auto& in : inputs) grids.push_back(&in.voxels);
  VtmBatch b;
  b.voxels = ToSparse(grids);
  b.voxels.hints = HintTensor(hints);
  b.target = torch::empty({static_cast<int64_t>(ids.size()), kVertices, 3});
  for (size_t i = 0; i < inputs.size(); ++i) {
    std::copy_n(inputs[i].target.data(), kVertices * 3, b.target[i].data_ptr<float>());
  }
  return b;
}

torch::Tensor FirstLayerWeightGradient(const SparseVoxels& v, const torch::Tensor& grad_out,
                                       torch::Tensor* rows) {
  const int64_t n = v.indices.size(0), b = v.batch();
  if (n == 0) {
    *rows = torch::empty({0}, torch::kInt64);
    return torch::zeros({0, grad_out.size(1)}, grad_out.options());
  }
  torch::Tensor sample = SampleOfEachIndex(v);
  auto [uniq, inverse, counts] = torch::_unique2(v.indices, /*sorted=*/false, /*return_inverse=*/true);
  // occupancy counts [U, B], then one product: gathering grad_out per occupied voxel instead
  // ([n, H], ~100 MB a batch) spent most of a training step in memory traffic
  torch::Tensor occupancy = torch::zeros({uniq.size(0), b}, grad_out.options());
  occupancy.index_put_({inverse, sample}, torch::ones({n}, grad_out.options()), /*accumulate=*/true);
  *rows = uniq;
  return occupancy.mm(grad_out);
}

VtmAdamStateImpl::VtmAdamStateImpl(VtmNet& net) {
  int k = 0;
  for (const auto& p : net->parameters()) {
    m.push_back(register_buffer("m" + std::to_string(k), torch::zeros_like(p)));
    v.push_back(register_buffer("v" + std::to_string(k), torch::zeros_like(p)));
    ++k;
  }
  step = register_buffer("step", torch::zeros({}, torch::kInt64));
}

double VtmLossAndGradients(VtmNet& net, const VtmBatch& batch, double beta, torch::Tensor* rows,
                           torch::Tensor* row_grad, StepTimes* times) {
  // The first layer's weight gradient is formed by hand from the gradient of its output (LibTorch
  // 1.13's sparse embedding_bag backward costs ~0.5 s a batch), touching only the occupied rows.
  Stopwatch forward;
  net->train();
  net->zero_grad();
  const SparseVoxels& v = batch.voxels;
  if (!net->input_weight.defined()) {  // the conv encoder: plain autograd, no sparse rows
    torch::Tensor loss = MinLabelingNll(net->Forward(v), batch.target, nullptr, beta).mean();
    if (times) times->forward += forward.Seconds();
    Stopwatch backward;
    loss.backward();
    *rows = torch::empty({0}, torch::kInt64);
    *row_grad = torch::empty({0});
    if (times) times->backward += backward.Seconds();
    return loss.item<double>();
  }
  torch::Tensor a;
  {
    torch::NoGradGuard no_grad;
    a = net->FirstLayerSparse(v);
  }
  a.requires_grad_(true);
  VtmOutput out = net->ForwardFromFirstLayer(a);
  torch::Tensor loss = MinLabelingNll(out, batch.target, nullptr, beta).mean();
  if (times) times->forward += forward.Seconds();
  Stopwatch backward;
  loss.backward();
  torch::NoGradGuard no_grad;
  const torch::Tensor ga = a.grad();  // [B, H]
  *row_grad = FirstLayerWeightGradient(v, ga, rows);
  net->input_bias.mutable_grad() = ga.sum(0);
  if (net->hint_weight.defined() && v.hints.defined()) {
    net->hint_weight.mutable_grad() = v.hints.t().mm(ga);
  }
  if (times) times->backward += backward.Seconds();
  return loss.item<double>();
}

double SignSgdStep(VtmNet& net, const VtmBatch& batch, double lr, double beta, StepTimes* times) {
  torch::Tensor rows, g;
  const double loss = VtmLossAndGradients(net, batch, beta, &rows, &g, times);
  Stopwatch update;
  torch::NoGradGuard no_grad;
  if (rows.numel() > 0) net->input_weight.index_add_(0, rows, g.sign_().mul_(-lr));
  for (auto& p : net->parameters()) {
    torch::Tensor pg = p.grad();
    if (!pg.defined() || p.is_same(net->input_weight)) continue;
    p.add_(pg.sign(), -lr);
  }
  if (times) times->update += update.Seconds();
  return loss;
}

double AdamStep(VtmNet& net, VtmAdamState& state, const VtmBatch& batch, double lr, double beta,
                StepTimes* times, double hint_lr_scale) {
  constexpr double b1 = 0.9, b2 = 0.999, eps = 1e-8;
  torch::Tensor rows, g;
  const double loss = VtmLossAndGradients(net, batch, beta, &rows, &g, times);
  Stopwatch update;
  torch::NoGradGuard no_grad;
  state->step.add_(1);
  const double t = static_cast<double>(state->step.item<int64_t>());
  // torch's form: lr / bc1 * m / (sqrt(v / bc2) + eps)
  const double step_size = lr / (1 - std::pow(b1, t));
  const double bc2_sqrt = std::sqrt(1 - std::pow(b2, t));
  auto params = net->parameters();
  for (size_t k = 0; k < params.size(); ++k) {
    torch::Tensor& p = params[k];
    torch::Tensor& m = state->m[k];
    torch::Tensor& v = state->v[k];
    if (p.is_same(net->input_weight)) {
      if (rows.numel() == 0) continue;
      torch::Tensor mr = m.index_select(0, rows).mul_(b1).add_(g, 1 - b1);
      torch::Tensor vr = v.index_select(0, rows).mul_(b2).addcmul_(g, g, 1 - b2);
      m.index_copy_(0, rows, mr);
      v.index_copy_(0, rows, vr);
      p.index_add_(0, rows, mr.div_(vr.sqrt_().div_(bc2_sqrt).add_(eps)).mul_(-step_size));
      continue;
    }
    const torch::Tensor pg = p.grad();
    if (!pg.defined()) continue;
    m.mul_(b1).add_(pg, 1 - b1);
    v.mul_(b2).addcmul_(pg, pg, 1 - b2);
    const double scale = p.is_same(net->hint_weight) ? hint_lr_scale : 1.0;
    p.addcdiv_(m, v.sqrt().div_(bc2_sqrt).add_(eps), -step_size * scale);
  }
  if (times) times->update += update.Seconds();
  return loss;
}

std::pair<double, double> EvaluateBatch(VtmNet& net, const VtmBatch& batch) {
  torch::NoGradGuard no_grad;
  net->eval();
  VtmOutput out = net->Forward(batch.voxels);
  const double loss = MinLabelingNll(out, batch.target).mean().item<double>();
  const int64_t b = batch.target.size(0);
  torch::Tensor t =
      batch.target.index_select(1, SymmetryTable().view({-1})).view({b, kSymmetries, kVertices, 3});
  torch::Tensor dist = (t - out.mu.unsqueeze(1)).norm(2, 3).mean(2);  // [B, 8]
  // cloth lengths: normalized distance / 1.4 (the default cloth's normalized side)
  const double err = std::get<0>(dist.min(1)).mean().item<double>() / (kClothSide * kNormScale);
  return {loss, err};
}

namespace {

uint64_t SampleSeed(uint64_t seed, uint64_t stream, uint64_t i) {
  return SplitMix64(SplitMix64(seed ^ (stream * 0x9E3779B97F4A7C15ull)) + i);
}

/// Loads the weights of model folder `dir` into `net` (--init): the same architecture only.
void InitFromModel(const std::string& dir, const VtmConfig& config, VtmNet& net) {
  const nn::ModelInfo info = nn::ReadModelInfo(dir, "vtm");
  const VtmConfig from = VtmConfig::FromJson(info.config);
  // the storage dtype and the preset's name do not change the net; everything else does, but
  // for hint inputs added to a net without them: their weight starts at zero
  const bool adds_hints = config.hint_inputs && !from.hint_inputs;
  if (from.hidden != config.hidden || from.canonical_heading != config.canonical_heading ||
      from.encoder != config.encoder || from.conv_channels != config.conv_channels ||
      (from.hint_inputs && !config.hint_inputs)) {
    throw InputError("--init " + dir + ": its net " + from.ToJson().dump() +
                     " is not the one being trained " + config.ToJson().dump());
  }
  if (!adds_hints) {
    nn::LoadWeights(dir, *net);
    return;
  }
  VtmNet source(from);
  nn::LoadWeights(dir, *source);
  torch::NoGradGuard no_grad;
  auto dst = net->named_parameters();
  for (const auto& p : source->named_parameters()) dst[p.key()].copy_(p.value());
}

}  // namespace

double ScheduledLr(const VtmTrainOptions& o, int epoch, long step, long total_steps) {
  if (o.schedule == LrSchedule::kExponential) return std::max(o.lr_min, o.lr * std::pow(o.lr_decay, epoch));
  if (step < o.warmup_steps) return o.lr * static_cast<double>(step + 1) / o.warmup_steps;
  const double span = std::max<long>(1, total_steps - 1 - o.warmup_steps);
  return nn::CosineRate(o.lr, o.lr_min, static_cast<double>(step - o.warmup_steps) / span);
}

namespace {

// The fixed validation inputs: val_samples frames spread evenly over the set, seeded.
std::vector<VtmBatch> ValidationBatches(const FrameSet& val, const VtmTrainOptions& options) {
  std::vector<VtmBatch> batches;
  const long n = std::min<long>(options.val_samples, std::max<long>(val.size(), 1));
  std::vector<long> ids;
  std::vector<uint64_t> seeds;
  for (long i = 0; i < n; ++i) {
    ids.push_back(static_cast<long>(static_cast<double>(i) * val.size() / n));
    seeds.push_back(SampleSeed(options.seed, 1, i));
    if (static_cast<int>(ids.size()) == options.batch_size || i + 1 == n) {
      batches.push_back(MakeBatch(val, ids, seeds, options.input));
      ids.clear();
      seeds.clear();
    }
  }
  return batches;
}

// The sample-weighted mean loss and mu error over the validation batches.
std::pair<double, double> Validate(VtmNet& net, const std::vector<VtmBatch>& batches) {
  double loss = 0, err = 0;
  long n = 0;
  for (const VtmBatch& vb : batches) {
    auto [l, e] = EvaluateBatch(net, vb);
    loss += l * vb.target.size(0);
    err += e * vb.target.size(0);
    n += vb.target.size(0);
  }
  return {loss / n, err / n};
}

// One epoch's updates: `batches` batches of random train frames drawn from Rng(seed, 1000 +
// epoch), synthesized by `workers` threads ahead of the step (0: on this thread). Returns the
// mean training loss; *lr is the last step's rate.
double TrainEpoch(VtmNet& net, VtmAdamState& adam, const FrameSet& train,
                  const VtmTrainOptions& options, int epoch, long batches, nn::TrainState* state,
                  Progress* progress, StepTimes* times, double* lr) {
  const bool use_adam = options.optimizer == VtmOptimizer::kAdam;
  const long total_steps = batches * options.epochs;
  Rng rng(options.seed, 1000 + epoch);
  std::vector<std::vector<long>> ids(batches);
  std::vector<std::vector<uint64_t>> seeds(batches);
  for (long b = 0; b < batches; ++b) {
    for (int i = 0; i < options.batch_size; ++i) {
      ids[b].push_back(static_cast<long>(rng.Below(train.size())));
      seeds[b].push_back(rng.NextU64());
    }
  }
  auto make = [&](long b) { return MakeBatch(train, ids[b], seeds[b], options.input); };
  std::deque<std::future<VtmBatch>> queue;
  long next = 0;
  auto refill = [&] {
    while (options.workers > 0 && next < batches &&
           static_cast<int>(queue.size()) < options.workers) {
      queue.push_back(std::async(std::launch::async, make, next++));
    }
  };
  double train_loss = 0;
  for (long b = 0; b < batches; ++b) {
    VtmBatch batch;
    Stopwatch wait;
    if (options.workers > 0) {
      refill();
      batch = queue.front().get();
      queue.pop_front();
      refill();
    } else {
      batch = make(next++);
    }
    times->synthesis += wait.Seconds();
    *lr = ScheduledLr(options, epoch, state->step, total_steps);
    const double loss = use_adam ? AdamStep(net, adam, batch, *lr, options.beta_nll, times,
                                            options.hint_lr_scale)
                                 : SignSgdStep(net, batch, *lr, options.beta_nll, times);
    if (!std::isfinite(loss)) throw ComputeError("VtM training diverged (loss " + std::to_string(loss) + ")");
    train_loss += loss;
    ++state->step;
    if (options.progress) {
      char extra[64];
      std::snprintf(extra, sizeof extra, "loss %.1f", train_loss / (b + 1));
      progress->Update(b + 1, static_cast<double>((b + 1) * options.batch_size), extra);
    }
  }
  return train_loss / batches;
}

// The loop state: fresh (no early stop: the epochs are a fixed schedule and the best one is
// kept), or the checkpoint's, with Adam's moments and the best epoch so far, when `resume`
// and the checkpoint was trained with the same options `opts`.
nn::TrainState StartState(const std::string& ckpt, const std::string& out, bool resume,
                          bool use_adam, const nlohmann::json& opts, VtmNet& net,
                          torch::optim::SGD& placeholder, VtmAdamState& adam,
                          VtmTrainSummary* summary) {
  nn::TrainState state;
  if (nn::HasCheckpoint(ckpt)) {
    if (!resume) {
      throw InputError(out + " already holds a training checkpoint: pass --resume to continue it "
                             "or choose another output folder");
    }
    state = nn::LoadCheckpoint(ckpt, *net, placeholder);
    if (use_adam) {
      nn::LoadModuleArchive((fs::path(ckpt) / "adam.pt").string(), *adam);
      if (adam->step.item<int64_t>() != state.step)
        throw InputError(ckpt + ": adam.pt is from another step than the checkpoint (" +
                         std::to_string(adam->step.item<int64_t>()) + " against " +
                         std::to_string(state.step) + ")");
    }
    if (state.extra.value("options", nlohmann::json()) != opts) {
      throw InputError(ckpt + ": the checkpoint was trained with other options (" +
                       state.extra.value("options", nlohmann::json()).dump() + ")");
    }
    summary->resumed = true;
    summary->best_val_mu_error = state.extra.value("best_val_mu_error", 0.0);
    summary->best_val_loss = state.extra.value("best_val_loss", 0.0);
  }
  state.stopping.patience = INT_MAX;
  state.stopping.min_delta = 0.0;
  return state;
}

// The checkpoint after an epoch: weights, Adam's moments (adam.pt, before state.json, which
// commits the checkpoint), the options and the best epoch so far.
void SaveRunCheckpoint(const std::string& ckpt, bool use_adam, const nlohmann::json& opts,
                       const VtmTrainSummary& summary, VtmNet& net,
                       torch::optim::SGD& placeholder, VtmAdamState& adam, nn::TrainState* state) {
  state->extra["options"] = opts;
  state->extra["best_val_mu_error"] = summary.best_val_mu_error;
  state->extra["best_val_loss"] = summary.best_val_loss;
  if (use_adam) {
    EnsureDirectory(ckpt);
    nn::SaveModuleArchive((fs::path(ckpt) / "adam.pt").string(), *adam);
  }
  nn::SaveCheckpoint(ckpt, *net, placeholder, *state);
}

}  // namespace

VtmTrainSummary TrainVtm(const FrameSet& train, const FrameSet& val, const std::string& out,
                         const VtmTrainOptions& options, bool resume,
                         const std::string& dataset_id) {
  options.Validate();
  if (train.size() == 0) throw InputError("training set: no frames");
  if (val.size() == 0) throw InputError("validation set: no frames");
  nn::ApplyThreadingPolicy();
  const std::string ckpt = (fs::path(out) / "checkpoint").string();
  const std::string log_path = (fs::path(out) / "log.csv").string();

  torch::manual_seed(options.seed);
  VtmNet net(options.net);
  // before anything is written: a resumed run's weights come from its checkpoint
  if (!options.init_from.empty() && !nn::HasCheckpoint(ckpt)) {
    InitFromModel(options.init_from, options.net, net);
  }
  EnsureDirectory(out);
  // SignSGD is stateless and done by hand (SignSgdStep); the SGD object only carries the
  // (empty) optimizer state that nn checkpoints expect.
  torch::optim::SGD placeholder(net->parameters(), torch::optim::SGDOptions(options.lr));
  VtmAdamState adam(net);  // archived beside the checkpoint (adam.pt) when training with Adam
  const bool use_adam = options.optimizer == VtmOptimizer::kAdam;
  VtmTrainSummary summary;
  const nlohmann::json opts = options.ToJson();
  nn::TrainState state = StartState(ckpt, out, resume, use_adam, opts, net, placeholder, adam,
                                    &summary);
  if (!summary.resumed) {
    std::error_code ec;
    if (fs::exists(log_path, ec)) fs::remove(log_path, ec);  // a fresh run starts a fresh log
  } else {
    nn::TrimLogToEpoch(log_path, state.epoch);
  }
  nn::CsvLog log(log_path, {"epoch", "step", "samples", "lr", "train_loss", "val_loss",
                            "val_mu_error", "epoch_seconds", "synthesis_s", "forward_s",
                            "backward_s", "update_s"});
  const std::vector<VtmBatch> val_batches = ValidationBatches(val, options);

  const long batches = std::max<long>(1, options.samples_per_epoch / options.batch_size);
  double seconds = 0;
  const int last_epoch = options.stop_after_epochs > 0
                            ? std::min(options.epochs, state.epoch + options.stop_after_epochs)
                            : options.epochs;
  for (int epoch = state.epoch; epoch < last_epoch; ++epoch) {
    const Stopwatch t0;
    StepTimes times;
    double lr = 0;
    Progress progress("vtm epoch " + std::to_string(epoch + 1) + "/" + std::to_string(options.epochs),
                      batches, "samples");
    const double train_loss =
        TrainEpoch(net, adam, train, options, epoch, batches, &state, &progress, &times, &lr);
    const auto [val_loss, val_err] = Validate(net, val_batches);
    const double dt = t0.Seconds();
    seconds += dt;
    if (options.progress) {
      char extra[128];
      std::snprintf(extra, sizeof extra, "train %.1f, val %.1f, val mu error %.4f, %.0f s",
                    train_loss, val_loss, val_err, dt);
      progress.Finish(extra);
    }
    log.Row({static_cast<double>(epoch + 1), static_cast<double>(state.step),
              static_cast<double>(state.step) * options.batch_size, lr, train_loss, val_loss,
              val_err, dt, times.synthesis, times.forward, times.backward, times.update});
    summary.last_train_loss = train_loss;
    // the saved model is the epoch of the lowest mu error (Table I's measure), whatever the loss
    if (state.stopping.Update(val_err, epoch + 1)) {
      summary.best_val_mu_error = val_err;
      summary.best_val_loss = val_loss;
      SaveVtmModel(out, net, dataset_id,
                   {{"epochs", epoch + 1},
                    {"steps", state.step},
                    {"val_loss", val_loss},
                    {"val_mu_error", val_err},
                    {"train_loss", train_loss},
                    {"options", opts},
                    {"train_frames", train.size()},
                    {"val_frames", val.size()}});
    }
    state.epoch = epoch + 1;
    SaveRunCheckpoint(ckpt, use_adam, opts, summary, net, placeholder, adam, &state);
    ++summary.epochs_this_run;
  }
  summary.epochs_done = state.epoch;
  summary.steps = state.step;
  summary.best_epoch = state.stopping.best_epoch;
  summary.seconds_per_epoch = summary.epochs_this_run ? seconds / summary.epochs_this_run : 0;
  return summary;
}

}  // namespace refold::estimate
