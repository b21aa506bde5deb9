// `refold train predictor`: trains the shape-transition net (paper §V-C; docs/predictor.md).

#include <cstdio>
#include <iostream>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "nn/threading.h"
#include "predict/config.h"
#include "predict/examples.h"
#include "predict/train.h"

namespace refold::cli {
namespace {

struct Args {  // the command's flags
  std::string preset = "compact", dataset, out, schedule = "constant";
  bool resume = false;
  int max_sequences = 0, val_sequences = 0;
  predict::TrainOptions o;
  double max_hours = 0;
  bool residual = false, cumulative = false, canonical = false, no_skip = false;
  int profile_steps = 0, vertex_hidden = 0, vertex_layers = 0, map_size = 0, map_channels = 0;
  int lstm_layers = 0, latent = 0;
};

// The net the flags ask for: the preset with the flags' changes.
predict::PredictorConfig ConfigOf(const Args& a) {
  auto config = predict::PredictorConfig::Preset(a.preset);
  if (a.residual) config.residual = true;
  if (a.cumulative) config.cumulative_input = true;
  if (a.canonical) config.canonical_heading = true;
  if (a.no_skip) config.skip = false;
  if (a.vertex_hidden > 0) config.vertex_hidden = a.vertex_hidden;
  if (a.vertex_layers > 0) config.vertex_layers = a.vertex_layers;
  if (a.map_size > 0) config.map_size = a.map_size;
  if (a.map_channels > 0) config.map_channels = a.map_channels;
  if (a.lstm_layers > 0) config.lstm_layers = a.lstm_layers;
  if (a.latent > 0) config.latent = a.latent;
  try {
    config.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  return config;
}

// --profile-steps: times the training steps by part and writes OUT/profile.json.
void Profile(const Args& a, const predict::PredictorConfig& config,
             const std::vector<predict::ManipulationExample>& train,
             const nn::ThreadingPlan& plan) {
  auto prof = predict::ProfileTraining(config, train, a.o, a.profile_steps);
  auto j = prof.ToJson();
  j["preset"] = a.preset;
  j["config"] = config.ToJson();
  j["batch"] = a.o.batch;
  j["loss_frames"] = a.o.loss_frames;
  j["loss_vertices"] = a.o.loss_vertices;
  j["bucket"] = a.o.bucket;
  j["train_manipulations"] = train.size();
  j["threads"] = plan.ToString();
  EnsureDirectory(a.out);
  WriteJsonFile(a.out + "/profile.json", j);
  const double n = prof.steps;
  std::printf("%d steps (batch %d, loss frames %d, loss vertices %d, bucket %d), seconds per "
              "step: batch %.4f, encoder %.4f, LSTM %.4f, decoder %.4f, backward %.4f, update "
              "%.4f, total %.4f; LSTM steps on padding %.1f %%, mean window %.1f frames; "
              "wrote %s/profile.json\n",
              prof.steps, a.o.batch, a.o.loss_frames, a.o.loss_vertices, a.o.bucket,
              prof.batch / n, prof.encoder / n, prof.lstm / n, prof.decoder / n,
              prof.backward / n, prof.update / n, prof.total() / n, 100 * prof.padded_fraction,
              prof.mean_window, a.out.c_str());
}

void Run(Args& a) {
  const predict::PredictorConfig config = ConfigOf(a);
  a.o.max_seconds = a.max_hours * 3600.0;
  a.o.cosine = a.schedule == "cosine";
  a.o.Validate();
  if (a.profile_steps < 0) throw InputError("--profile-steps must be >= 1");
  // bad input first, before any output
  predict::CheckTrainSetup(config, a.o);
  if (a.profile_steps == 0) predict::CheckTrainOutput(a.out, a.resume);
  std::string dataset_id = predict::DatasetId(a.dataset);
  auto plan = nn::ApplyThreadingPolicy();
  predict::ReuseFreedMemory();
  std::fprintf(stderr, "threads: %s\n", plan.ToString().c_str());
  auto train = predict::LoadExamples(a.dataset, "train", a.max_sequences);
  if (a.profile_steps > 0) return Profile(a, config, train, plan);
  auto val = predict::LoadExamples(a.dataset, "val", a.val_sequences);
  std::fprintf(stderr, "training %s predictor on %zu manipulations, validating on %zu\n",
               a.preset.c_str(), train.size(), val.size());
  auto s = predict::TrainPredictor(config, train, val, a.o, a.out, a.resume, dataset_id);
  std::printf("%s after %d epochs (%ld steps): best validation MSE %.6f at epoch %d, "
              "%.1f s/epoch; model in %s\n",
              s.message.c_str(), s.epochs, s.steps, s.best_val_loss, s.best_epoch,
              s.seconds_per_epoch, a.out.c_str());
}

void AddTrainPredictor(CLI::App& app) {
  CLI::App* train = Group(app, "train", "Train a net");
  auto* cmd = train->add_subcommand(
      "predictor", "Train the shape-transition net (encoder-LSTM-decoder) on a dataset");
  auto a = std::make_shared<Args>();
  cmd->add_option("--preset", a->preset,
                  "net: compact (trains here), paper (§V-B), vertex (compact's encoder and "
                  "LSTM, per-vertex decoder; our addition) or grid (the vertex decoder with a "
                  "convolutional LSTM whose state lies on the cloth's grid; our addition)")
      ->check(CLI::IsMember({"compact", "paper", "vertex", "grid", "tiny"}));
  cmd->add_option("--dataset", a->dataset, "dataset directory (meta.json + part-*.h5)")->required();
  cmd->add_option("--out", a->out,
                  "model folder to write (model.pt, model.json, train_log.csv, "
                  "checkpoint/)")
      ->required();
  cmd->add_option("--epochs", a->o.epochs, "maximum epochs (early stopping ends sooner)");
  cmd->add_flag("--resume", a->resume, "continue from OUT/checkpoint");
  cmd->add_option("--batch", a->o.batch, "examples per Adam step");
  cmd->add_option("--lr", a->o.learning_rate, "Adam learning rate (cosine: the first step's)");
  cmd->add_option("--schedule", a->schedule,
                  "constant, or cosine: the rate falls from --lr to --lr-min at the last step "
                  "of --epochs")
      ->check(CLI::IsMember({"constant", "cosine"}))->capture_default_str();
  cmd->add_option("--lr-min", a->o.lr_min, "the cosine's last learning rate")->capture_default_str();
  cmd->add_option("--init", a->o.init_from,
                  "start from this model folder's weights (same config; fine-tuning with a "
                  "fresh Adam state and schedule)");
  cmd->add_option("--patience", a->o.patience, "epochs without validation improvement to stop");
  cmd->add_flag("--residual", a->residual,
                "decode the change since the input shape instead of the shape (our addition)");
  cmd->add_flag("--cumulative", a->cumulative,
                "also feed the LSTM the hands' displacement so far (our addition)");
  cmd->add_flag("--canonical", a->canonical,
                "predict in a frame turned so the hands' total displacement points along +x "
                "(our addition)");
  cmd->add_option("--loss-frames", a->o.loss_frames,
                  "decoded frames per example in the training loss: the last + uniform others "
                  "(0: all, paper; a few make a step several times cheaper)");
  cmd->add_option("--loss-vertices", a->o.loss_vertices,
                  "with --loss-frames: vertices per step in the training loss, drawn at random "
                  "(0: all 1024; the vertex decoder then decodes only those)")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--distance-loss", a->o.distance_loss,
                "with --loss-frames: train on the mean vertex distance (Table III's metric) "
                "instead of the MSE; validation stays the MSE");
  cmd->add_option("--reconstruction-weight", a->o.reconstruction_weight,
                  "weight of an auxiliary loss: the autoencoder's reconstruction of the input "
                  "shape (0: off, the paper; our addition, direct decoding only)");
  cmd->add_option("--bucket", a->o.bucket,
                  "bucket windows by length: pools of N batches sorted by window length before "
                  "they are cut into batches (0: off)");
  cmd->add_option("--profile-steps", a->profile_steps,
                  "time N training steps by part (batch, encoder, LSTM, decoder, backward, "
                  "update, padding), write OUT/profile.json and stop (no training)");
  cmd->add_option("--vertex-hidden", a->vertex_hidden, "vertex decoder: per-vertex width");
  cmd->add_option("--vertex-layers", a->vertex_layers, "vertex decoder: per-vertex hidden layers");
  cmd->add_option("--map-size", a->map_size,
                  "vertex decoder: side of the latent's coarse map (grid: of the recurrent state)");
  cmd->add_option("--map-channels", a->map_channels,
                  "vertex decoder: channels of that map (grid: of the recurrent state)");
  cmd->add_flag("--no-skip", a->no_skip,
                "vertex decoder: without the encoder's feature maps at every vertex");
  cmd->add_option("--lstm-layers", a->lstm_layers, "LSTM layers (0: the preset's)");
  cmd->add_option("--latent", a->latent, "latent size = LSTM units (0: the preset's)");
  cmd->add_option("--max-frames", a->o.max_frames,
                  "cap on the frames after the start frame (0: to the manipulation's end)");
  cmd->add_option("--steps-per-epoch", a->o.steps_per_epoch,
                  "optimizer steps per epoch (0: one pass over the training manipulations)");
  cmd->add_option("--seed", a->o.seed, "seed of batches, start frames, angles, initial weights");
  cmd->add_flag("!--no-rotate", a->o.rotate, "switch off rotation augmentation");
  cmd->add_option("--max-sequences", a->max_sequences,
                  "use at most this many training sequences (0: all)");
  cmd->add_option("--val-sequences", a->val_sequences,
                  "use at most this many validation sequences (0: all)");
  cmd->add_option("--max-hours", a->max_hours, "stop after the epoch that passes this (0: off)");
  cmd->callback([a] { Run(*a); });
}

CommandRegistrar reg(60, AddTrainPredictor);

}  // namespace
}  // namespace refold::cli
