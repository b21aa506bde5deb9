#include "estimate/train.h"

#include <chrono>
#include <climits>
#include <cmath>
#include <deque>
#include <filesystem>
#include <future>
#include <iostream>
#include <limits>
#include <stdexcept>

#include "core/atomic_file.h"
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

DatasetFrames::DatasetFrames(std::shared_ptr<const Dataset> dataset, const std::string& split,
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
  }
  t.sequence = e.seq;
  t.frame = e.frame;
  t.first_step = e.first;
  return t;
}

void VtmTrainOptions::Validate() const {
  net.Validate();
  auto fail = [](const std::string& m) { throw std::invalid_argument("VtmTrainOptions." + m); };
  if (epochs < 1) fail("epochs must be >= 1");
  if (samples_per_epoch < 1) fail("samples_per_epoch must be >= 1");
  if (val_samples < 1) fail("val_samples must be >= 1");
  if (batch_size < 1) fail("batch_size must be >= 1");
  if (!(lr > 0) || !std::isfinite(lr)) fail("lr must be finite and > 0");
  if (!(lr_decay > 0 && lr_decay <= 1)) fail("lr_decay must be in (0, 1]");
  if (!(lr_min >= 0) || !std::isfinite(lr_min)) fail("lr_min must be finite and >= 0");
  if (workers < 0 || workers > 16) fail("workers must be in [0, 16]");
  input.Validate();
}

nlohmann::json VtmTrainOptions::ToJson() const {
  return {{"net", net.ToJson()},
          {"samples_per_epoch", samples_per_epoch},
          {"val_samples", val_samples},
          {"batch_size", batch_size},
          {"lr", lr},
          {"lr_decay", lr_decay},
          {"lr_min", lr_min},
          {"seed", seed},
          {"input",
           {{"occlusion", input.occlusion},
            {"duplicates", input.duplicates},
            {"noise_std", input.noise_std},
            {"mirror_probability", input.mirror_probability},
            {"rotation_max_deg", input.rotation_max_deg},
            {"tilt_max_deg", input.tilt_max_deg},
            {"z_shift_max", input.z_shift_max}}}};
}

VtmBatch MakeBatch(const FrameSet& frames, const std::vector<long>& ids,
                   const std::vector<uint64_t>& seeds, const TrainingInputOptions& options) {
  std::vector<TrainingInput> inputs;
  inputs.reserve(ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    const TruthFrame t = frames.Get(ids[i]);
    inputs.push_back(SynthesizeTrainingInput(t.mesh, t.grippers, seeds[i], options));
  }
  std::vector<const VoxelGrid*> grids;
  for (const auto& in : inputs) grids.push_back(&in.voxels);
  VtmBatch b;
  b.voxels = ToSparse(grids);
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
  torch::Tensor ends = torch::cat({v.offsets.slice(0, 1), torch::full({1}, n, torch::kInt64)});
  torch::Tensor sample = torch::repeat_interleave(torch::arange(b, torch::kInt64), ends - v.offsets);
  auto [uniq, inverse, counts] = torch::_unique2(v.indices, /*sorted=*/false, /*return_inverse=*/true);
  // occupancy counts [U, B], then one product: gathering grad_out per occupied voxel instead
  // ([n, H], ~100 MB a batch) spent most of a training step in memory traffic
  torch::Tensor occupancy = torch::zeros({uniq.size(0), b}, grad_out.options());
  occupancy.index_put_({inverse, sample}, torch::ones({n}, grad_out.options()), /*accumulate=*/true);
  *rows = uniq;
  return occupancy.mm(grad_out);
}

double SignSgdStep(VtmNet& net, const VtmBatch& batch, double lr) {
  // The first layer's weight gradient is formed by hand from the gradient of its output (LibTorch
  // 1.13's sparse embedding_bag backward costs ~0.5 s a batch), touching only the occupied rows.
  net->train();
  net->zero_grad();
  const SparseVoxels& v = batch.voxels;
  torch::Tensor a;
  {
    torch::NoGradGuard no_grad;
    a = net->FirstLayerSparse(v);
  }
  a.requires_grad_(true);
  VtmOutput out = net->ForwardFromFirstLayer(a);
  torch::Tensor loss = MinLabelingNll(out, batch.target).mean();
  loss.backward();
  torch::NoGradGuard no_grad;
  const torch::Tensor ga = a.grad();  // [B, H]
  torch::Tensor rows;
  torch::Tensor g = FirstLayerWeightGradient(v, ga, &rows);
  if (rows.numel() > 0) net->input_weight.index_add_(0, rows, g.sign_().mul_(-lr));
  net->input_bias.add_(ga.sum(0).sign(), -lr);
  for (auto& p : net->parameters()) {
    torch::Tensor g = p.grad();
    if (!g.defined()) continue;
    p.add_(g.sign(), -lr);
  }
  return loss.item<double>();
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

double EpochLr(const VtmTrainOptions& o, int epoch) {
  return std::max(o.lr_min, o.lr * std::pow(o.lr_decay, epoch));
}

}  // namespace

VtmTrainSummary TrainVtm(const FrameSet& train, const FrameSet& val, const std::string& out,
                         const VtmTrainOptions& options, bool resume,
                         const std::string& dataset_id) {
  options.Validate();
  if (train.size() == 0) throw InputError("training set: no frames");
  if (val.size() == 0) throw InputError("validation set: no frames");
  nn::ApplyThreadingPolicy();
  EnsureDirectory(out);
  const std::string ckpt = (fs::path(out) / "checkpoint").string();
  const std::string log_path = (fs::path(out) / "log.csv").string();

  torch::manual_seed(options.seed);
  VtmNet net(options.net);
  // SignSGD is stateless and done by hand (SignSgdStep); the SGD object only carries the
  // (empty) optimizer state that nn checkpoints expect.
  torch::optim::SGD placeholder(net->parameters(), torch::optim::SGDOptions(options.lr));
  nn::TrainState state;
  state.stopping.patience = INT_MAX;
  state.stopping.min_delta = 0.0;
  VtmTrainSummary summary;
  const nlohmann::json opts = options.ToJson();
  if (nn::HasCheckpoint(ckpt)) {
    if (!resume) {
      throw InputError(out + " already holds a training checkpoint: pass --resume to continue it "
                             "or choose another output folder");
    }
    state = nn::LoadCheckpoint(ckpt, *net, placeholder);
    if (state.extra.value("options", nlohmann::json()) != opts) {
      throw InputError(ckpt + ": the checkpoint was trained with other options (" +
                       state.extra.value("options", nlohmann::json()).dump() + ")");
    }
    summary.resumed = true;
    summary.best_val_mu_error = state.extra.value("best_val_mu_error", 0.0);
  } else if (std::error_code ec; fs::exists(log_path, ec)) {
    fs::remove(log_path, ec);  // a fresh run starts a fresh log
  }
  state.stopping.patience = INT_MAX;
  nn::CsvLog log(log_path, {"epoch", "step", "lr", "train_loss", "val_loss", "val_mu_error",
                            "epoch_seconds"});

  // the fixed validation inputs
  std::vector<VtmBatch> val_batches;
  {
    const long n = std::min<long>(options.val_samples, std::max<long>(val.size(), 1));
    std::vector<long> ids;
    std::vector<uint64_t> seeds;
    for (long i = 0; i < n; ++i) {
      ids.push_back(static_cast<long>(static_cast<double>(i) * val.size() / n));
      seeds.push_back(SampleSeed(options.seed, 1, i));
      if (static_cast<int>(ids.size()) == options.batch_size || i + 1 == n) {
        val_batches.push_back(MakeBatch(val, ids, seeds, options.input));
        ids.clear();
        seeds.clear();
      }
    }
  }

  const long batches = std::max<long>(1, options.samples_per_epoch / options.batch_size);
  double seconds = 0;
  for (int epoch = state.epoch; epoch < options.epochs; ++epoch) {
    const auto t0 = std::chrono::steady_clock::now();
    const double lr = EpochLr(options, epoch);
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
    Progress progress("vtm epoch " + std::to_string(epoch + 1) + "/" + std::to_string(options.epochs),
                      batches, "samples");
    double train_loss = 0;
    for (long b = 0; b < batches; ++b) {
      VtmBatch batch;
      if (options.workers > 0) {
        refill();
        batch = queue.front().get();
        queue.pop_front();
        refill();
      } else {
        batch = make(next++);
      }
      const double loss = SignSgdStep(net, batch, lr);
      if (!std::isfinite(loss)) throw ComputeError("VtM training diverged (loss " + std::to_string(loss) + ")");
      train_loss += loss;
      ++state.step;
      if (options.progress) {
        char extra[64];
        std::snprintf(extra, sizeof extra, "loss %.1f", train_loss / (b + 1));
        progress.Update(b + 1, static_cast<double>((b + 1) * options.batch_size), extra);
      }
    }
    train_loss /= batches;
    double val_loss = 0, val_err = 0;
    for (const VtmBatch& vb : val_batches) {
      auto [l, e] = EvaluateBatch(net, vb);
      val_loss += l * vb.target.size(0);
      val_err += e * vb.target.size(0);
    }
    long nval = 0;
    for (const VtmBatch& vb : val_batches) nval += vb.target.size(0);
    val_loss /= nval;
    val_err /= nval;
    const double dt =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    seconds += dt;
    if (options.progress) {
      char extra[128];
      std::snprintf(extra, sizeof extra, "train %.1f, val %.1f, val mu error %.4f, %.0f s",
                    train_loss, val_loss, val_err, dt);
      progress.Finish(extra);
    }
    log.Row({static_cast<double>(epoch + 1), static_cast<double>(state.step), lr, train_loss,
             val_loss, val_err, dt});
    summary.last_train_loss = train_loss;
    if (state.stopping.Update(val_loss, epoch + 1)) {
      summary.best_val_mu_error = val_err;
      nlohmann::json training = {{"epochs", epoch + 1},
                                 {"steps", state.step},
                                 {"val_loss", val_loss},
                                 {"val_mu_error", val_err},
                                 {"train_loss", train_loss},
                                 {"options", opts},
                                 {"train_frames", train.size()},
                                 {"val_frames", val.size()}};
      SaveVtmModel(out, net, dataset_id, training);
    }
    state.epoch = epoch + 1;
    state.extra["options"] = opts;
    state.extra["best_val_mu_error"] = summary.best_val_mu_error;
    nn::SaveCheckpoint(ckpt, *net, placeholder, state);
    ++summary.epochs_this_run;
  }
  summary.epochs_done = state.epoch;
  summary.steps = state.step;
  summary.best_val_loss = state.stopping.best;
  summary.best_epoch = state.stopping.best_epoch;
  summary.seconds_per_epoch = summary.epochs_this_run ? seconds / summary.epochs_this_run : 0;
  return summary;
}

}  // namespace refold::estimate
