#include "predict/train.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/rng.h"
#include "nn/training.h"
#include "predict/predictor.h"

namespace refold::predict {
namespace fs = std::filesystem;

void TrainOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("TrainOptions." + m); };
  if (epochs < 1) fail("epochs must be >= 1");
  if (batch < 1) fail("batch must be >= 1");
  if (!(learning_rate > 0)) fail("learning_rate must be > 0");
  if (!(grad_clip >= 0)) fail("grad_clip must be >= 0");
  if (patience < 1) fail("patience must be >= 1");
  if (!(min_delta >= 0)) fail("min_delta must be >= 0");
  if (max_frames < 0) fail("max_frames must be >= 0");
  if (loss_frames < 0) fail("loss_frames must be >= 0");
  if (steps_per_epoch < 0) fail("steps_per_epoch must be >= 0");
  if (val_starts < 1) fail("val_starts must be >= 1");
  if (!(max_seconds >= 0)) fail("max_seconds must be >= 0");
  if (!(reconstruction_weight >= 0)) fail("reconstruction_weight must be >= 0");
}

double ValidationLoss(Predictor& predictor, const std::vector<ManipulationExample>& val,
                      int starts, int max_frames, int batch) {
  torch::NoGradGuard no_grad;
  predictor.net()->eval();
  double sum = 0, weight = 0;
  Rng unused(0);
  for (int s = 0; s < starts; ++s) {
    for (size_t b0 = 0; b0 < val.size(); b0 += batch) {
      std::vector<const ManipulationExample*> group;
      int fixed = 0;
      for (size_t k = b0; k < std::min(val.size(), b0 + batch); ++k) group.push_back(&val[k]);
      // start s * n / starts of each example: same start index rule per example
      for (const auto* ex : group) {
        std::vector<const ManipulationExample*> one{ex};
        fixed = static_cast<int>(ex->steps() * s / starts);
        Batch bt = MakeBatch(one, &unused, false, max_frames, fixed);
        auto pred = predictor.net()->forward(bt.shape, bt.motions);
        double frames = bt.mask.sum().item<double>();
        sum += MaskedMse(pred, bt).item<double>() * frames;
        weight += frames;
      }
    }
  }
  predictor.net()->train();
  return weight > 0 ? sum / weight : 0.0;
}

torch::Tensor SampledFramesMse(ShapeNet& net, const Batch& batch, int frames, Rng* rng) {
  ShapeNetImpl::Canonical in = net->ToCanonical(batch.shape, batch.motions);
  auto latents = net->Latents(net->Encode(in.shape), in.motions);  // [B, T, L]
  const int64_t b = latents.size(0), l = latents.size(2);
  auto lengths = batch.mask.sum(1).to(torch::kLong);
  std::vector<int64_t> index(b * frames);
  for (int64_t k = 0; k < b; ++k) {
    const int64_t len = std::max<int64_t>(1, lengths[k].item<int64_t>());
    index[k * frames] = len - 1;
    for (int j = 1; j < frames; ++j) index[k * frames + j] = static_cast<int64_t>(rng->Below(len));
  }
  auto idx = torch::tensor(index, torch::kLong).view({b, frames});
  auto chosen = latents.gather(1, idx.unsqueeze(2).expand({b, frames, l}));
  auto shapes = net->FromCanonical(net->DecodeFrames(in.shape, chosen), in.heading);
  auto target = batch.target.gather(1, idx.view({b, frames, 1, 1}).expand({b, frames, kVertices, 3}));
  return (shapes - target).pow(2).mean();
}

torch::Tensor ReconstructionMse(ShapeNet& net, const Batch& batch) {
  ShapeNetImpl::Canonical in = net->ToCanonical(batch.shape, batch.motions);
  auto shapes = net->FromCanonical(net->Decode(net->Encode(in.shape)).unsqueeze(1), in.heading);
  return (shapes.squeeze(1) - batch.shape.slice(2, 0, 3)).pow(2).mean();
}

void CheckTrainSetup(const PredictorConfig& config, const TrainOptions& options) {
  if (config.residual && options.reconstruction_weight > 0) {
    throw InputError("--reconstruction-weight needs direct decoding: a residual net (--residual) "
                     "decodes the change since s_i, not s_i");
  }
}

void CheckTrainOutput(const std::string& out_dir, bool resume) {
  const std::string ckpt = (fs::path(out_dir) / "checkpoint").string();
  if (resume && !nn::HasCheckpoint(ckpt)) {
    throw InputError("--resume: no checkpoint in " + ckpt);
  }
  if (!resume && nn::HasCheckpoint(ckpt)) {
    throw InputError(out_dir + " already holds a training checkpoint: pass --resume to continue "
                     "or choose another --out");
  }
}

TrainSummary TrainPredictor(const PredictorConfig& config,
                            const std::vector<ManipulationExample>& train,
                            const std::vector<ManipulationExample>& val,
                            const TrainOptions& options, const std::string& out_dir, bool resume,
                            const std::string& dataset_id) {
  config.Validate();
  options.Validate();
  if (train.empty()) throw InputError("training set is empty");
  if (val.empty()) throw InputError("validation set is empty");
  CheckTrainSetup(config, options);
  EnsureDirectory(out_dir);
  const std::string ckpt = (fs::path(out_dir) / "checkpoint").string();
  auto t0 = std::chrono::steady_clock::now();

  torch::manual_seed(options.seed);
  Predictor predictor(config);
  auto& net = predictor.net();
  net->train();
  torch::optim::Adam adam(net->parameters(),
                          torch::optim::AdamOptions(options.learning_rate));
  nn::TrainState state;
  state.stopping.patience = options.patience;
  state.stopping.min_delta = options.min_delta;
  CheckTrainOutput(out_dir, resume);
  if (resume) {
    state = nn::LoadCheckpoint(ckpt, *net, adam);
    state.stopping.patience = options.patience;  // options may change on resume
    state.stopping.min_delta = options.min_delta;
    // and so may the step size (a lower --lr on resume is a fine-tuning phase); the
    // optimizer archive carries the old one
    for (auto& group : adam.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(options.learning_rate);
    }
  }
  nn::CsvLog log((fs::path(out_dir) / "train_log.csv").string(),
                 {"epoch", "step", "train_loss", "val_loss", "best_val_loss", "seconds"});

  const int steps = options.steps_per_epoch > 0
                        ? options.steps_per_epoch
                        : static_cast<int>((train.size() + options.batch - 1) / options.batch);
  TrainSummary summary;
  double last_train = 0;
  int epochs_this_run = 0;
  while (state.epoch < options.epochs && !state.stopping.ShouldStop()) {
    const int epoch = state.epoch;  // 0-based epoch being run
    Rng rng(options.seed, 1000 + static_cast<uint64_t>(epoch));
    // shuffled order of the training examples for this epoch
    std::vector<size_t> order(train.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    for (size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[rng.Below(k)]);
    Progress bar("epoch " + std::to_string(epoch + 1), steps, "steps");
    double loss_sum = 0;
    size_t cursor = 0;
    for (int s = 0; s < steps; ++s) {
      std::vector<const ManipulationExample*> group;
      for (int k = 0; k < options.batch; ++k) {
        group.push_back(&train[order[cursor++ % order.size()]]);
      }
      Batch bt = MakeBatch(group, &rng, options.rotate, options.max_frames);
      adam.zero_grad();
      auto loss = options.loss_frames > 0
                      ? SampledFramesMse(net, bt, options.loss_frames, &rng)
                      : MaskedMse(net->forward(bt.shape, bt.motions), bt);
      double prediction_loss = loss.item<double>();
      if (options.reconstruction_weight > 0) {
        loss = loss + options.reconstruction_weight * ReconstructionMse(net, bt);
      }
      loss.backward();
      if (options.grad_clip > 0) {
        torch::nn::utils::clip_grad_norm_(net->parameters(), options.grad_clip);
      }
      adam.step();
      ++state.step;
      double l = prediction_loss;  // the logged train loss stays the prediction's
      if (!std::isfinite(loss.item<double>())) {
        throw ComputeError("training diverged (loss " + std::to_string(l) + ") at epoch " +
                           std::to_string(epoch + 1) + "; lower --lr");
      }
      loss_sum += l;
      if (options.progress) {
        char extra[64];
        std::snprintf(extra, sizeof extra, "loss %.5f", loss_sum / (s + 1));
        bar.Update(s + 1, -1, extra);
      }
    }
    last_train = loss_sum / steps;
    double val_loss = ValidationLoss(predictor, val, options.val_starts, options.max_frames,
                                     options.batch);
    state.epoch = epoch + 1;
    bool best = state.stopping.Update(val_loss, state.epoch);
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (options.progress) {
      char extra[128];
      std::snprintf(extra, sizeof extra, "train %.5f val %.5f%s", last_train, val_loss,
                    best ? " (best)" : "");
      bar.Finish(extra);
    }
    log.Row({static_cast<double>(state.epoch), static_cast<double>(state.step), last_train,
             val_loss, state.stopping.best, secs});
    if (best) {
      nn::ModelInfo info;
      info.dataset_id = dataset_id;
      info.normalization = {{"frame", "per-manipulation: XY box centre of the cloth at the "
                                      "manipulation's first frame, scale 1.4/0.24 per meter"},
                            {"scale_per_meter", 1.4 / 0.24},
                            {"motion_scale", config.motion_scale}};
      info.training = {{"epoch", state.epoch},
                       {"step", state.step},
                       {"train_loss", last_train},
                       {"val_loss", val_loss},
                       {"train_examples", train.size()},
                       {"val_examples", val.size()},
                       {"batch", options.batch},
                       {"learning_rate", options.learning_rate},
                       {"rotate", options.rotate},
                       {"max_frames", options.max_frames},
                       {"loss_frames", options.loss_frames},
                       {"reconstruction_weight", options.reconstruction_weight},
                       {"seed", options.seed}};
      predictor.Save(out_dir, info);
    }
    nn::SaveCheckpoint(ckpt, *net, adam, state);
    ++epochs_this_run;
    if (options.max_seconds > 0 && secs > options.max_seconds) {
      summary.message = "stopped by the time limit";
      break;
    }
  }
  summary.converged = state.stopping.ShouldStop();
  if (summary.message.empty()) {
    summary.message = summary.converged ? "validation loss converged (early stopping)"
                                        : "reached the epoch limit";
  }
  summary.epochs = state.epoch;
  summary.steps = state.step;
  summary.best_val_loss = state.stopping.best;
  summary.best_epoch = state.stopping.best_epoch;
  summary.final_train_loss = last_train;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary.seconds_per_epoch = epochs_this_run ? summary.seconds / epochs_this_run : 0;
  return summary;
}

}  // namespace refold::predict
