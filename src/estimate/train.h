#pragma once
// VtM training (paper §IV-A-4): loss = min over the 8 labelings of the ground truth of the
// Gaussian NLL (eq. 2) or its beta-NLL form, SignSGD updates (p -= lr * sign(grad), the paper's)
// or Adam (lazy in the sparse first layer: only the rows of occupied voxels), a per-epoch or a
// warm-up + cosine learning-rate schedule, inputs synthesized per sample by
// perception's SynthesizeTrainingInput (self- and hand occlusion from a randomly offset camera,
// duplicated noisy points, mirroring, rotation, tilt and z-shift). Random frames of the train
// split each epoch; a fixed, seeded validation set every epoch; resumable checkpoints; a CSV log.
//
// Output folder: model.pt + model.json (the best validation epoch so far), log.csv,
// checkpoint/ (the last finished epoch, for --resume).

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.h"
#include "estimate/vtm.h"
#include "perception/training_input.h"

namespace refold::data {
class Dataset;
}

namespace refold::estimate {

/// One ground-truth frame: the mesh (world, meters) and the grippers (world; NaN: not holding).
struct TruthFrame {
  Points mesh;
  std::vector<Eigen::Vector3d> grippers;
  std::array<int, 2> grasped = {-1, -1};  ///< the vertex each hand holds (-1: none)
  int sequence = -1, frame = -1;  ///< where it came from (-1: not from a dataset)
  bool first_step = false;        ///< the frame belongs to the sequence's first manipulation
};

/// Indexable frames (of a dataset split, or in memory for tests). Get is thread-safe.
class FrameSet {
 public:
  virtual ~FrameSet() = default;
  virtual long size() const = 0;
  virtual TruthFrame Get(long i) const = 0;
};

/// Every frame of the sequences of one split of a dataset (train, val, test, all), optionally
/// only those of the first manipulation, optionally every `every`-th.
class DatasetFrames : public FrameSet {
 public:
  DatasetFrames(std::shared_ptr<const data::Dataset> dataset, const std::string& split,
                bool first_step_only = false, int every = 1, int max_sequences = -1);
  long size() const override { return static_cast<long>(index_.size()); }
  TruthFrame Get(long i) const override;
  const data::Dataset& dataset() const { return *dataset_; }

 private:
  std::shared_ptr<const data::Dataset> dataset_;
  struct Entry {
    int seq, frame;
    bool first;
  };
  std::vector<Entry> index_;
};

/// Several frame sets one after another (the training frames of a dataset and of extra ones:
/// `refold train vtm --extra-dataset`). The parts must outlive it.
class JoinedFrames : public FrameSet {
 public:
  explicit JoinedFrames(std::vector<const FrameSet*> parts);
  long size() const override { return total_; }
  TruthFrame Get(long i) const override;

 private:
  std::vector<const FrameSet*> parts_;
  std::vector<long> starts_;  // index of each part's first frame
  long total_ = 0;
};

/// Frames held in memory.
class MemoryFrames : public FrameSet {
 public:
  explicit MemoryFrames(std::vector<TruthFrame> frames) : frames_(std::move(frames)) {}
  long size() const override { return static_cast<long>(frames_.size()); }
  TruthFrame Get(long i) const override { return frames_.at(i); }

 private:
  std::vector<TruthFrame> frames_;
};

enum class VtmOptimizer { kSignSgd, kAdam };
enum class LrSchedule { kExponential, kCosine };

struct VtmTrainOptions {
  VtmConfig net = VtmConfig::Compact();  ///< architecture (preset)
  int epochs = 30;                  ///< epochs to train (a resumed run continues to this many)
  int stop_after_epochs = 0;        ///< stop this run after so many epochs (0: run to `epochs`)
  long samples_per_epoch = 16384;   ///< random train frames per epoch
  long val_samples = 512;           ///< fixed validation frames (every epoch the same inputs)
  int batch_size = 32;
  VtmOptimizer optimizer = VtmOptimizer::kSignSgd;  ///< the paper's SignSGD, or Adam
  double lr = 2e-4;                 ///< SignSGD step / Adam learning rate of epoch 0 (the peak)
  /// kExponential: lr of epoch e = max(lr_min, lr * lr_decay^e). kCosine: linear warm-up over
  /// warmup_steps, then a cosine from lr down to lr_min at the last step of `epochs`.
  LrSchedule schedule = LrSchedule::kExponential;
  double lr_decay = 0.9;            ///< per-epoch factor (kExponential)
  double lr_min = 1e-5;             ///< floor (kExponential) / final lr (kCosine)
  long warmup_steps = 0;            ///< steps of linear warm-up (kCosine)
  double beta_nll = 0;              ///< beta of the beta-NLL (0: the paper's NLL), in [0, 1]
  /// Adam: the hint weight (VtmConfig::hint_inputs) learns at this multiple of lr, in (0, 1e4]:
  /// it starts at zero beside weights that have trained for hours.
  double hint_lr_scale = 1;
  uint64_t seed = 1;                ///< frame draws, inputs, init
  /// A model folder whose weights the net starts from (same architecture) instead of a random
  /// init: fine-tuning, with a fresh optimizer and schedule. Empty: random init.
  std::string init_from;
  int workers = 1;                  ///< input-synthesis threads beside the training thread
  perception::TrainingInputOptions input;  ///< occlusion, noise, augmentation (perception defaults)
  bool progress = true;             ///< progress line on stderr
  void Validate() const;
  nlohmann::json ToJson() const;    ///< what --resume checks against
};

struct VtmTrainSummary {
  int epochs_done = 0;              ///< epochs completed in total (incl. before a resume)
  int epochs_this_run = 0;
  long steps = 0;
  double best_val_loss = 0;         ///< mean per-sample min-over-labelings NLL
  double best_val_mu_error = 0;     ///< mean vertex error of mu (min over labelings), cloth lengths
  int best_epoch = -1;
  double last_train_loss = 0;
  double seconds_per_epoch = 0;     ///< mean over this run's epochs (train + validation)
  bool resumed = false;
};

/// A batch of synthesized training inputs.
struct VtmBatch {
  SparseVoxels voxels;
  torch::Tensor target;  ///< [B, 1024, 3] normalized, in the input's frame
};

/// Synthesizes the inputs of frames `ids` of `frames` with per-sample seeds `seeds`.
VtmBatch MakeBatch(const FrameSet& frames, const std::vector<long>& ids,
                   const std::vector<uint64_t>& seeds,
                   const perception::TrainingInputOptions& options);

/// The first layer's weight gradient from the gradient of its output `grad_out` [B, H]: row u of
/// dL/dW is the sum of grad_out[b] over the samples b holding voxel u. Returns the occupied rows
/// (`rows`, [U]) and their gradients [U, H]; every other row's gradient is zero. Equals the dense
/// autograd gradient of x * W (test); formed as one [U, B] x [B, H] product.
torch::Tensor FirstLayerWeightGradient(const SparseVoxels& voxels, const torch::Tensor& grad_out,
                                       torch::Tensor* rows);

/// Wall seconds of the phases of training steps, summed.
struct StepTimes {
  double synthesis = 0, forward = 0, backward = 0, update = 0;
};

/// Adam's moments for every parameter of a VtmNet, as buffers (so a checkpoint archives them).
/// The first layer's rows move only when their voxel is occupied (lazy Adam): their moments
/// decay only then, as torch's SparseAdam does.
class VtmAdamStateImpl : public torch::nn::Module {
 public:
  explicit VtmAdamStateImpl(VtmNet& net);
  std::vector<torch::Tensor> m, v;  ///< in the order of net->parameters()
  torch::Tensor step;               ///< int64 scalar: Adam steps taken
};
TORCH_MODULE(VtmAdamState);

/// The batch's forward (sparse path), loss (mean min-labeling NLL, beta-NLL with beta > 0) and
/// backward; fills the parameters' gradients except the first layer's weight, whose occupied
/// rows and their gradient come back in `rows` and `row_grad`. Returns the batch loss.
double VtmLossAndGradients(VtmNet& net, const VtmBatch& batch, double beta, torch::Tensor* rows,
                           torch::Tensor* row_grad, StepTimes* times = nullptr);

/// One SignSGD step on a batch: forward (sparse path), mean min-labeling NLL, backward,
/// p -= lr * sign(grad) for every parameter (the sparse first-layer gradient touches only the
/// rows of occupied voxels). Returns the batch loss before the step.
double SignSgdStep(VtmNet& net, const VtmBatch& batch, double lr, double beta = 0,
                   StepTimes* times = nullptr);

/// One Adam step (beta1 0.9, beta2 0.999, eps 1e-8, bias-corrected) on a batch; the first
/// layer's weight rows of unoccupied voxels are left alone. Returns the batch loss before it.
double AdamStep(VtmNet& net, VtmAdamState& state, const VtmBatch& batch, double lr,
                double beta = 0, StepTimes* times = nullptr, double hint_lr_scale = 1);

/// The learning rate of optimizer step `step` (0-based) of a run of `total_steps`.
double ScheduledLr(const VtmTrainOptions& options, int epoch, long step, long total_steps);

/// Mean per-sample loss and mean mu vertex error (cloth lengths, min over labelings) of `net`
/// on a batch, no gradient.
std::pair<double, double> EvaluateBatch(VtmNet& net, const VtmBatch& batch);

/// Trains (or, with `resume`, continues from OUT/checkpoint) and writes the model folder `out`.
/// `dataset_id` goes into model.json. InputError on a resume whose options differ.
VtmTrainSummary TrainVtm(const FrameSet& train, const FrameSet& val, const std::string& out,
                         const VtmTrainOptions& options, bool resume,
                         const std::string& dataset_id = "");

}  // namespace refold::estimate
