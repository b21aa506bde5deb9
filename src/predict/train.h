#pragma once
// Training of the shape-transition net (paper §V-C): random start frame per example, MSE over
// the predicted and true s_{i+1:n}, rotation augmentation about z, Adam, early stopping on the
// validation loss; checkpoints in OUT/checkpoint/, the best model in OUT/ (model.pt +
// model.json), a CSV log OUT/train_log.csv, --resume from the checkpoint.

#include <functional>
#include <string>
#include <vector>

#include "predict/config.h"
#include "predict/examples.h"
#include "predict/net.h"

namespace refold::predict {

struct TrainOptions {
  int epochs = 200;            ///< upper bound on epochs (early stopping usually ends sooner)
  int batch = 16;              ///< examples per Adam step
  double learning_rate = 1e-3; ///< Adam step size (with `cosine`: at the first step)
  /// The step size falls along a cosine from learning_rate at step 0 to lr_min at the last step
  /// of `epochs` (a resumed run keeps the curve). false: constant.
  bool cosine = false;
  double lr_min = 1e-5;        ///< the cosine's last step size
  /// A model folder whose weights the net starts from (the same config) instead of a random
  /// init: fine-tuning, with a fresh Adam state, step count and schedule. Empty: random init.
  std::string init_from;
  double grad_clip = 1.0;      ///< max gradient norm (0: off); keeps the LSTM stable
  int patience = 8;            ///< validation evaluations without improvement before stopping
  double min_delta = 1e-3;     ///< relative validation improvement that resets patience
  bool rotate = true;          ///< rotation augmentation about z (meshes and motions together)
  int max_frames = 0;          ///< cap on the window after the start frame (0: to the end, paper)
  int loss_frames = 0;         ///< decoded frames per example in the training loss: its last
                               ///< frame + uniform others (0: every frame, paper)
  int loss_vertices = 0;       ///< with loss_frames: vertices per step in the training loss,
                               ///< drawn without replacement (0: all 1024)
  bool distance_loss = false;  ///< with loss_frames: the mean vertex distance (Table III's
                               ///< metric) instead of the MSE; validation stays the MSE
  double reconstruction_weight = 0;  ///< weight of an auxiliary loss: the decoder's shape from
                                     ///< the encoder's latent of s_i against s_i (0: off, paper)
  int steps_per_epoch = 0;     ///< optimizer steps per epoch (0: one pass, ceil(train / batch))
  int bucket = 0;              ///< windows bucketed by length: per pool of `bucket` batches the
                               ///< starts are drawn, the windows sorted by length and cut into
                               ///< batches, whose order is shuffled (0: off, batches padded to
                               ///< their longest random window)
  int val_starts = 3;          ///< fixed start frames per validation example (0, n/3, 2n/3)
  uint64_t seed = 1;           ///< batches, starts, angles and initial weights
  double max_seconds = 0;      ///< stop (after a whole epoch, with a checkpoint) past this (0: off)
  bool progress = true;        ///< progress line on stderr
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// What the sampled training loss decodes and how it scores it.
struct SampledLoss {
  int frames = 8;          ///< decoded frames per example: its last + frames - 1 uniform others
  int vertices = 0;        ///< vertices per step, the same for the whole batch (0: all 1024)
  bool distance = false;   ///< mean vertex distance instead of the MSE
};
/// Forward seconds of one loss evaluation by part (ProfileTraining).
struct PhaseTimes {
  double encoder = 0, lstm = 0, decoder = 0;
};
/// The training loss over `loss.frames` decoded frames per example instead of all T: the
/// example's last target frame plus frames - 1 drawn uniformly (with replacement) from its
/// window, and over `loss.vertices` vertices drawn without replacement. The decoder dominates a
/// step's cost, so this is ~(T/frames)(1024/vertices) times cheaper; validation stays exact.
torch::Tensor SampledFramesLoss(ShapeNet& net, const Batch& batch, const SampledLoss& loss,
                                Rng* rng, PhaseTimes* times = nullptr);
/// The SampledLoss that `options` ask for (loss_frames > 0).
SampledLoss SampledLossOf(const TrainOptions& options);

/// MSE of the autoencoder alone: Decode(Encode(s_i)) against s_i's xyz (the batch's input
/// shapes), in the caller's frame. Direct decoding only (a residual net decodes a change).
torch::Tensor ReconstructionMse(ShapeNet& net, const Batch& batch);

struct TrainSummary {
  bool converged = false;      ///< stopped by early stopping (else by epochs / time)
  int epochs = 0;              ///< epochs completed in total (including resumed ones)
  long steps = 0;
  double best_val_loss = 0;    ///< normalized-units MSE of the saved model
  int best_epoch = -1;
  double final_train_loss = 0;
  double seconds = 0;          ///< this run's wall time
  double seconds_per_epoch = 0;
  std::string message;
};

/// Trains a `config` net on `train`, early-stops on `val`, writes `out_dir`. With `resume`,
/// continues from `out_dir`/checkpoint (InputError if there is none or it does not fit
/// `config`). `dataset_id` goes into model.json.
TrainSummary TrainPredictor(const PredictorConfig& config,
                            const std::vector<ManipulationExample>& train,
                            const std::vector<ManipulationExample>& val,
                            const TrainOptions& options, const std::string& out_dir, bool resume,
                            const std::string& dataset_id = "");

/// Throws InputError when `out_dir` holds a checkpoint and `resume` is false, or holds none
/// and `resume` is true (checked by TrainPredictor too; commands call it before loading data).
void CheckTrainOutput(const std::string& out_dir, bool resume);

/// Throws InputError when `options` ask for what `config` cannot train: a reconstruction loss
/// on a residual net, an `init_from` model of another config (checked by TrainPredictor too;
/// commands call it before loading data).
void CheckTrainSetup(const PredictorConfig& config, const TrainOptions& options);

/// Seconds per part over `steps` training steps of a fresh `config` net (the schedule of
/// TrainPredictor's first epoch: batches, starts, angles, `options.loss_frames`, bucketing),
/// with Adam updates, so the numbers are those of a real run.
struct TrainingProfile {
  int steps = 0;
  double batch = 0;     ///< drawing the windows and building the padded batch tensors
  double encoder = 0;   ///< forward, encoder
  double lstm = 0;      ///< forward, LSTM over the padded window
  double decoder = 0;   ///< forward, decoding the loss frames and the loss
  double backward = 0;  ///< the whole backward pass
  double update = 0;    ///< gradient clipping and the Adam step
  double padded_fraction = 0;  ///< LSTM steps spent on padding / all LSTM steps
  double mean_window = 0;      ///< mean window length (frames)
  double total() const { return batch + encoder + lstm + decoder + backward + update; }
  nlohmann::json ToJson() const;
};
TrainingProfile ProfileTraining(const PredictorConfig& config,
                                const std::vector<ManipulationExample>& train,
                                const TrainOptions& options, int steps);

/// Validation loss: masked MSE over fixed start frames, no rotation.
double ValidationLoss(class Predictor& predictor, const std::vector<ManipulationExample>& val,
                      int starts, int max_frames, int batch);

}  // namespace refold::predict
