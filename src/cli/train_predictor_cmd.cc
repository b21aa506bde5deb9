// `refold train predictor`: trains the shape-transition net (paper §V-C; docs/predictor.md).

#include <cstdio>
#include <iostream>

#include "cli/command.h"
#include "core/error.h"
#include "nn/threading.h"
#include "predict/config.h"
#include "predict/examples.h"
#include "predict/train.h"

namespace refold::cli {
namespace {

void AddTrainPredictor(CLI::App& app) {
  CLI::App* train = Group(app, "train", "Train a net");
  auto* cmd = train->add_subcommand(
      "predictor", "Train the shape-transition net (encoder-LSTM-decoder) on a dataset");
  struct Args {
    std::string preset = "compact", dataset, out;
    bool resume = false;
    int max_sequences = 0, val_sequences = 0;
    predict::TrainOptions o;
    double max_hours = 0;
    bool residual = false, cumulative = false, canonical = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--preset", a->preset, "net size: compact (trains here) or paper (§V-B)")
      ->check(CLI::IsMember({"compact", "paper", "tiny"}));
  cmd->add_option("--dataset", a->dataset, "dataset directory (meta.json + part-*.h5)")
      ->required();
  cmd->add_option("--out", a->out, "model folder to write (model.pt, model.json, train_log.csv, "
                                    "checkpoint/)")
      ->required();
  cmd->add_option("--epochs", a->o.epochs, "maximum epochs (early stopping ends sooner)");
  cmd->add_flag("--resume", a->resume, "continue from OUT/checkpoint");
  cmd->add_option("--batch", a->o.batch, "examples per Adam step");
  cmd->add_option("--lr", a->o.learning_rate, "Adam learning rate");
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
  cmd->add_option("--reconstruction-weight", a->o.reconstruction_weight,
                  "weight of an auxiliary loss: the autoencoder's reconstruction of the input "
                  "shape (0: off, the paper; our addition, direct decoding only)");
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
  cmd->callback([a] {
    auto config = predict::PredictorConfig::Preset(a->preset);
    if (a->residual) config.residual = true;
    if (a->cumulative) config.cumulative_input = true;
    if (a->canonical) config.canonical_heading = true;
    a->o.max_seconds = a->max_hours * 3600.0;
    a->o.Validate();
    // bad input first, before any output
    predict::CheckTrainSetup(config, a->o);
    predict::CheckTrainOutput(a->out, a->resume);
    std::string dataset_id = predict::DatasetId(a->dataset);
    auto plan = nn::ApplyThreadingPolicy();
    std::fprintf(stderr, "threads: %s\n", plan.ToString().c_str());
    auto train = predict::LoadExamples(a->dataset, "train", a->max_sequences);
    auto val = predict::LoadExamples(a->dataset, "val", a->val_sequences);
    std::fprintf(stderr, "training %s predictor on %zu manipulations, validating on %zu\n",
                 a->preset.c_str(), train.size(), val.size());
    auto s = predict::TrainPredictor(config, train, val, a->o, a->out, a->resume,
                                     dataset_id);
    std::printf("%s after %d epochs (%ld steps): best validation MSE %.6f at epoch %d, "
                "%.1f s/epoch; model in %s\n",
                s.message.c_str(), s.epochs, s.steps, s.best_val_loss, s.best_epoch,
                s.seconds_per_epoch, a->out.c_str());
  });
}

CommandRegistrar reg(60, AddTrainPredictor);

}  // namespace
}  // namespace refold::cli
