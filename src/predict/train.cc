#include "predict/train.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/clock.h"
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
  if (loss_vertices < 0 || loss_vertices > kVertices) fail("loss_vertices must be in [0, 1024]");
  if (loss_vertices > 0 && loss_frames == 0) fail("loss_vertices needs loss_frames > 0");
  if (distance_loss && loss_frames == 0) fail("distance_loss needs loss_frames > 0");
  if (steps_per_epoch < 0) fail("steps_per_epoch must be >= 0");
  if (bucket < 0) fail("bucket must be >= 0");
  if (val_starts < 1) fail("val_starts must be >= 1");
  if (!(max_seconds >= 0)) fail("max_seconds must be >= 0");
  if (!(lr_min >= 0) || !(lr_min <= learning_rate)) fail("lr_min must be in [0, learning_rate]");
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

namespace {
double Since(Stopwatch* t) {
  const double d = t->Seconds();
  *t = Stopwatch();
  return d;
}
}  // namespace

SampledLoss SampledLossOf(const TrainOptions& options) {
  return {options.loss_frames, options.loss_vertices, options.distance_loss};
}

torch::Tensor SampledFramesLoss(ShapeNet& net, const Batch& batch, const SampledLoss& loss,
                                Rng* rng, PhaseTimes* times) {
  Stopwatch clock;
  ShapeNetImpl::Canonical in = net->ToCanonical(batch.shape, batch.motions);
  ShapeNetImpl::Encoding enc = net->EncodeMaps(in.shape);
  if (times) times->encoder += Since(&clock);
  auto latents = net->Latents(enc.latent, in.motions, in.shape);  // [B, T, L]
  if (times) times->lstm += Since(&clock);
  const int64_t b = latents.size(0);
  const int frames = loss.frames;
  auto lengths = batch.mask.sum(1).to(torch::kLong);
  std::vector<int64_t> index(b * frames);
  for (int64_t k = 0; k < b; ++k) {
    const int64_t len = std::max<int64_t>(1, lengths[k].item<int64_t>());
    index[k * frames] = len - 1;
    for (int j = 1; j < frames; ++j) index[k * frames + j] = static_cast<int64_t>(rng->Below(len));
  }
  auto idx = torch::tensor(index, torch::kLong).view({b, frames});
  torch::Tensor vertices;  // undefined: all
  if (loss.vertices > 0 && loss.vertices < kVertices) {
    // a partial Fisher-Yates shuffle: the first `vertices` of a random permutation
    std::vector<int64_t> perm(kVertices);
    for (int v = 0; v < kVertices; ++v) perm[v] = v;
    for (int v = 0; v < loss.vertices; ++v) {
      std::swap(perm[v], perm[v + rng->Below(kVertices - v)]);
    }
    perm.resize(loss.vertices);
    vertices = torch::tensor(perm, torch::kLong);
  }
  auto shapes = net->FromCanonical(
      net->DecodeAt(in.shape, enc, in.motions, latents, idx, vertices), in.heading);
  auto target = batch.target.gather(1, idx.view({b, frames, 1, 1}).expand({b, frames, kVertices, 3}));
  if (vertices.defined()) target = target.index_select(2, vertices);
  auto diff = shapes - target;
  // the distance's gradient is finite at 0 thanks to the small floor under the root
  auto value = loss.distance ? (diff.pow(2).sum(-1) + 1e-12).sqrt().mean() : diff.pow(2).mean();
  if (times) times->decoder += Since(&clock);
  return value;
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
  if (config.vertex_decoder() && options.reconstruction_weight > 0) {
    throw InputError("--reconstruction-weight needs direct decoding: the vertex decoder "
                     "outputs s_i plus a change");
  }
  if (config.vertex_decoder() && config.residual) {
    throw InputError("--residual: the vertex decoder always outputs s_i plus a change");
  }
  if (!options.init_from.empty()) {
    const nn::ModelInfo info = nn::ReadModelInfo(options.init_from, "predictor");
    const PredictorConfig from = PredictorConfig::FromJson(info.config);
    if (from.ToJson() != config.ToJson()) {
      throw InputError("--init " + options.init_from + ": its net " + from.ToJson().dump() +
                       " is not the one being trained " + config.ToJson().dump());
    }
  }
}

namespace {

// One epoch's batches: example indices and start frames per step. Without bucketing the starts
// are left to MakeBatch (-1), which draws them as the batch is built.
struct EpochPlan {
  std::vector<std::vector<const ManipulationExample*>> groups;
  std::vector<std::vector<int64_t>> starts;  // empty per step without bucketing
};

EpochPlan PlanEpoch(const std::vector<ManipulationExample>& train, const TrainOptions& options,
                    int steps, Rng* rng) {
  std::vector<size_t> order(train.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  for (size_t k = order.size(); k > 1; --k) std::swap(order[k - 1], order[rng->Below(k)]);
  EpochPlan plan;
  size_t cursor = 0;
  if (options.bucket <= 0) {
    for (int s = 0; s < steps; ++s) {
      std::vector<const ManipulationExample*> group;
      for (int k = 0; k < options.batch; ++k) {
        group.push_back(&train[order[cursor++ % order.size()]]);
      }
      plan.groups.push_back(group);
      plan.starts.emplace_back();
    }
    return plan;
  }
  for (int s0 = 0; s0 < steps; s0 += options.bucket) {
    const int batches = std::min(options.bucket, steps - s0);
    struct Item {
      int64_t length, start;
      const ManipulationExample* ex;
    };
    std::vector<Item> items;
    for (int k = 0; k < batches * options.batch; ++k) {
      const auto* ex = &train[order[cursor++ % order.size()]];
      const int64_t n = ex->steps();
      if (n < 1) throw InputError("a manipulation example has no motion frames");
      int64_t start = static_cast<int64_t>(rng->Below(static_cast<uint64_t>(n)));
      int64_t len = n - start;
      if (options.max_frames > 0) len = std::min<int64_t>(len, options.max_frames);
      items.push_back({len, start, ex});
    }
    std::stable_sort(items.begin(), items.end(),
                     [](const Item& a, const Item& b) { return a.length < b.length; });
    std::vector<int> perm(batches);
    for (int k = 0; k < batches; ++k) perm[k] = k;
    for (int k = batches; k > 1; --k) std::swap(perm[k - 1], perm[rng->Below(k)]);
    for (int k : perm) {
      std::vector<const ManipulationExample*> group;
      std::vector<int64_t> starts;
      for (int j = 0; j < options.batch; ++j) {
        group.push_back(items[k * options.batch + j].ex);
        starts.push_back(items[k * options.batch + j].start);
      }
      plan.groups.push_back(group);
      plan.starts.push_back(starts);
    }
  }
  return plan;
}

Batch PlannedBatch(const EpochPlan& plan, int s, Rng* rng, const TrainOptions& options) {
  return plan.starts[s].empty()
             ? MakeBatch(plan.groups[s], rng, options.rotate, options.max_frames)
             : MakeBatchAt(plan.groups[s], plan.starts[s], rng, options.rotate,
                           options.max_frames);
}

}  // namespace

nlohmann::json TrainingProfile::ToJson() const {
  auto per = [&](double x) { return steps ? x / steps : 0.0; };
  return {{"steps", steps},
          {"seconds_per_step",
           {{"batch", per(batch)}, {"encoder", per(encoder)}, {"lstm", per(lstm)},
            {"decoder", per(decoder)}, {"backward", per(backward)}, {"update", per(update)},
            {"total", per(total())}}},
          {"lstm_padded_fraction", padded_fraction},
          {"mean_window_frames", mean_window}};
}

TrainingProfile ProfileTraining(const PredictorConfig& config,
                                const std::vector<ManipulationExample>& train,
                                const TrainOptions& options, int steps) {
  config.Validate();
  options.Validate();
  CheckTrainSetup(config, options);
  if (train.empty()) throw InputError("training set is empty");
  if (steps < 1) throw InputError("--profile-steps must be >= 1");
  torch::manual_seed(options.seed);
  ShapeNet net(config);
  net->train();
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(options.learning_rate));
  TrainingProfile prof;
  double real = 0, padded = 0, windows = 0;
  int done = 0;
  for (int epoch = 0; done < steps; ++epoch) {
    Rng rng(options.seed, 1000 + static_cast<uint64_t>(epoch));
    const int per_epoch =
        options.steps_per_epoch > 0
            ? options.steps_per_epoch
            : static_cast<int>((train.size() + options.batch - 1) / options.batch);
    EpochPlan plan = PlanEpoch(train, options, per_epoch, &rng);
    for (int s = 0; s < per_epoch && done < steps; ++s, ++done) {
      Stopwatch clock;
      Batch bt = PlannedBatch(plan, s, &rng, options);
      prof.batch += Since(&clock);
      const double lengths = bt.mask.sum().item<double>();
      real += lengths;
      padded += static_cast<double>(bt.mask.numel());
      windows += static_cast<double>(bt.mask.size(0));
      adam.zero_grad();
      PhaseTimes t;
      torch::Tensor loss;
      if (options.loss_frames > 0) {
        loss = SampledFramesLoss(net, bt, SampledLossOf(options), &rng, &t);
      } else {
        // every frame: the forward by parts
        Stopwatch c;
        ShapeNetImpl::Canonical in = net->ToCanonical(bt.shape, bt.motions);
        ShapeNetImpl::Encoding enc = net->EncodeMaps(in.shape);
        t.encoder += Since(&c);
        auto latents = net->Latents(enc.latent, in.motions, in.shape);
        t.lstm += Since(&c);
        const int64_t b = latents.size(0), f = latents.size(1);
        auto idx = torch::arange(f, torch::kLong).unsqueeze(0).expand({b, f});
        loss = MaskedMse(net->FromCanonical(net->DecodeAt(in.shape, enc, in.motions, latents, idx),
                                            in.heading),
                         bt);
        t.decoder += Since(&c);
      }
      if (options.reconstruction_weight > 0) {
        loss = loss + options.reconstruction_weight * ReconstructionMse(net, bt);
      }
      prof.encoder += t.encoder;
      prof.lstm += t.lstm;
      clock = Stopwatch();
      prof.decoder += t.decoder;
      loss.backward();
      prof.backward += Since(&clock);
      if (options.grad_clip > 0) {
        torch::nn::utils::clip_grad_norm_(net->parameters(), options.grad_clip);
      }
      adam.step();
      prof.update += Since(&clock);
    }
  }
  prof.steps = done;
  prof.padded_fraction = padded > 0 ? 1.0 - real / padded : 0.0;
  prof.mean_window = windows > 0 ? real / windows : 0.0;
  return prof;
}

namespace {

double CosineLr(const TrainOptions& o, long step, int steps_per_epoch) {
  const long last = std::max<long>(1, static_cast<long>(o.epochs) * steps_per_epoch - 1);
  return nn::CosineRate(o.learning_rate, o.lr_min, static_cast<double>(step) / last);
}

void SetLearningRate(torch::optim::Adam* adam, double lr) {
  for (auto& group : adam->param_groups()) {
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
  }
}

}  // namespace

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

namespace {

// One Adam step on batch `bt`: the prediction loss (sampled frames with loss_frames, else every
// frame), plus the reconstruction loss when asked, backward, clipping, the update. Returns the
// prediction loss (the logged train loss).
double TrainStep(ShapeNet& net, torch::optim::Adam& adam, const Batch& bt,
                 const TrainOptions& options, int epoch, Rng* rng) {
  adam.zero_grad();
  auto loss = options.loss_frames > 0 ? SampledFramesLoss(net, bt, SampledLossOf(options), rng)
                                      : MaskedMse(net->forward(bt.shape, bt.motions), bt);
  const double prediction_loss = loss.item<double>();
  if (options.reconstruction_weight > 0) {
    loss = loss + options.reconstruction_weight * ReconstructionMse(net, bt);
  }
  loss.backward();
  if (options.grad_clip > 0) torch::nn::utils::clip_grad_norm_(net->parameters(), options.grad_clip);
  adam.step();
  if (!std::isfinite(loss.item<double>())) {
    throw ComputeError("training diverged (loss " + std::to_string(prediction_loss) +
                       ") at epoch " + std::to_string(epoch + 1) + "; lower --lr");
  }
  return prediction_loss;
}

// The loop state: fresh, or the checkpoint's (weights and Adam's moments into `net` and
// `adam`) with this run's patience and step size.
nn::TrainState StartState(const std::string& ckpt, bool resume, const TrainOptions& options,
                          ShapeNet& net, torch::optim::Adam* adam) {
  nn::TrainState state;
  if (resume) {
    state = nn::LoadCheckpoint(ckpt, *net, *adam);
    // options may change on resume, and so may the step size (a lower --lr on resume is a
    // fine-tuning phase); the optimizer archive carries the old one
    SetLearningRate(adam, options.learning_rate);
  }
  state.stopping.patience = options.patience;
  state.stopping.min_delta = options.min_delta;
  return state;
}

// The steps of epoch state->epoch: the epoch's seeded plan of batches (shuffled, bucketed by
// window length with options.bucket), the schedule's rate, one Adam update per batch. Returns
// the mean training loss.
double RunEpoch(ShapeNet& net, torch::optim::Adam& adam,
                const std::vector<ManipulationExample>& train, const TrainOptions& options,
                int steps, nn::TrainState* state, Progress* bar) {
  const int epoch = state->epoch;
  Rng rng(options.seed, 1000 + static_cast<uint64_t>(epoch));
  EpochPlan plan = PlanEpoch(train, options, steps, &rng);
  double loss_sum = 0;
  for (int s = 0; s < steps; ++s) {
    Batch bt = PlannedBatch(plan, s, &rng, options);
    if (options.cosine) SetLearningRate(&adam, CosineLr(options, state->step, steps));
    loss_sum += TrainStep(net, adam, bt, options, epoch, &rng);
    ++state->step;
    if (options.progress) {
      char extra[64];
      std::snprintf(extra, sizeof extra, "loss %.5f", loss_sum / (s + 1));
      bar->Update(s + 1, -1, extra);
    }
  }
  return loss_sum / steps;
}

// model.json's record of how the saved weights were trained.
nn::ModelInfo TrainedModelInfo(const PredictorConfig& config, const TrainOptions& options,
                               const nn::TrainState& state, double train_loss, double val_loss,
                               size_t train_examples, size_t val_examples,
                               const std::string& dataset_id) {
  nn::ModelInfo info;
  info.dataset_id = dataset_id;
  info.normalization = {{"frame", "per-manipulation: XY box centre of the cloth at the "
                                  "manipulation's first frame, scale 1.4/0.24 per meter"},
                        {"scale_per_meter", 1.4 / 0.24},
                        {"motion_scale", config.motion_scale}};
  info.training = {{"epoch", state.epoch},
                   {"step", state.step},
                   {"train_loss", train_loss},
                   {"val_loss", val_loss},
                   {"train_examples", train_examples},
                   {"val_examples", val_examples},
                   {"batch", options.batch},
                   {"learning_rate", options.learning_rate},
                   {"schedule", options.cosine ? "cosine" : "constant"},
                   {"lr_min", options.lr_min},
                   {"init_from", options.init_from},
                   {"rotate", options.rotate},
                   {"max_frames", options.max_frames},
                   {"loss_frames", options.loss_frames},
                   {"loss_vertices", options.loss_vertices},
                   {"distance_loss", options.distance_loss},
                   {"reconstruction_weight", options.reconstruction_weight},
                   {"bucket", options.bucket},
                   {"seed", options.seed}};
  return info;
}

}  // namespace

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
  const std::string ckpt = (fs::path(out_dir) / "checkpoint").string();
  Stopwatch t0;

  torch::manual_seed(options.seed);
  Predictor predictor(config);
  CheckTrainOutput(out_dir, resume);
  // before anything is written: a resumed run's weights come from its checkpoint
  // (--init; CheckTrainSetup above has read its model.json and checked the config)
  if (!resume && !options.init_from.empty()) nn::LoadWeights(options.init_from, *predictor.net());
  EnsureDirectory(out_dir);
  auto& net = predictor.net();
  net->train();
  torch::optim::Adam adam(net->parameters(),
                          torch::optim::AdamOptions(options.learning_rate));
  nn::TrainState state = StartState(ckpt, resume, options, net, &adam);
  const std::string log_path = (fs::path(out_dir) / "train_log.csv").string();
  if (resume) nn::TrimLogToEpoch(log_path, state.epoch);
  nn::CsvLog log(log_path,
                 {"epoch", "step", "train_loss", "val_loss", "best_val_loss", "seconds", "lr"});

  const int steps = options.steps_per_epoch > 0
                        ? options.steps_per_epoch
                        : static_cast<int>((train.size() + options.batch - 1) / options.batch);
  TrainSummary summary;
  double last_train = 0;
  int epochs_this_run = 0;
  while (state.epoch < options.epochs && !state.stopping.ShouldStop()) {
    const int epoch = state.epoch;  // 0-based epoch being run
    Progress bar("epoch " + std::to_string(epoch + 1), steps, "steps");
    last_train = RunEpoch(net, adam, train, options, steps, &state, &bar);
    double val_loss = ValidationLoss(predictor, val, options.val_starts, options.max_frames,
                                     options.batch);
    state.epoch = epoch + 1;
    bool best = state.stopping.Update(val_loss, state.epoch);
    double secs = t0.Seconds();
    if (options.progress) {
      char extra[128];
      std::snprintf(extra, sizeof extra, "train %.5f val %.5f%s", last_train, val_loss,
                    best ? " (best)" : "");
      bar.Finish(extra);
    }
    log.Row({static_cast<double>(state.epoch), static_cast<double>(state.step), last_train,
             val_loss, state.stopping.best, secs,
             static_cast<torch::optim::AdamOptions&>(adam.param_groups()[0].options()).lr()});
    if (best) {
      predictor.Save(out_dir, TrainedModelInfo(config, options, state, last_train, val_loss,
                                               train.size(), val.size(), dataset_id));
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
  summary.seconds = t0.Seconds();
  summary.seconds_per_epoch = epochs_this_run ? summary.seconds / epochs_this_run : 0;
  return summary;
}

}  // namespace refold::predict
