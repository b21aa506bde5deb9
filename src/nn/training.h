#pragma once
// Training-loop helpers shared by the nets: a CSV loss log, early stopping on the validation
// loss, and resumable checkpoints (module + optimizer + loop state) in `OUT/checkpoint/`.

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace refold::nn {

/// An append-only CSV log (`epoch,step,train_loss,val_loss,...`). Opening an existing log with
/// the same header appends (resume); a different header is an InputError. Each row is flushed.
class CsvLog {
 public:
  CsvLog(const std::string& path, const std::vector<std::string>& columns);
  void Row(const std::vector<double>& values);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  size_t columns_;
  std::ofstream out_;
};

/// Keeps the header and the rows of the CSV log at `path` whose first field (the epoch,
/// counted from 1) is at most `epochs`: a resumed run's log then holds only the epochs its
/// checkpoint holds (a run killed after an epoch's row but before committing that epoch's
/// checkpoint runs the epoch again on resume, and would log it twice). No file: nothing.
void TrimLogToEpoch(const std::string& path, int epochs);

/// Early stopping on a validation loss: stop after `patience` evaluations without an
/// improvement of more than `min_delta` (relative) over the best so far.
struct EarlyStopping {
  int patience = 5;         ///< evaluations without improvement before stopping (>= 1)
  double min_delta = 1e-3;  ///< relative improvement that counts, >= 0
  double best = std::numeric_limits<double>::infinity();
  int best_epoch = -1;
  int since_best = 0;

  void Validate() const;
  /// Records the loss of `epoch`; returns true when it is a new best.
  bool Update(double loss, int epoch);
  bool ShouldStop() const { return since_best >= patience; }
  nlohmann::json ToJson() const;
  void FromJson(const nlohmann::json& j);
};

/// Loop state saved with a checkpoint.
struct TrainState {
  int epoch = 0;             ///< epochs completed
  long step = 0;             ///< optimizer steps taken
  uint64_t rng_state = 0;    ///< caller's RNG position (e.g. a seed + epoch scheme)
  EarlyStopping stopping;
  nlohmann::json extra = nlohmann::json::object();
  nlohmann::json ToJson() const;
  static TrainState FromJson(const nlohmann::json& j);
};

/// Writes `dir`/model.pt, `dir`/optimizer.pt and `dir`/state.json atomically (state last, so a
/// checkpoint exists only once complete; state.json records model.pt's hash).
void SaveCheckpoint(const std::string& dir, const torch::nn::Module& module,
                    const torch::optim::Optimizer& optimizer, const TrainState& state);

/// True when `dir`/state.json exists.
bool HasCheckpoint(const std::string& dir);

/// Restores module weights, optimizer state and loop state; InputError when the checkpoint is
/// incomplete, corrupt or does not fit the module.
TrainState LoadCheckpoint(const std::string& dir, torch::nn::Module& module,
                          torch::optim::Optimizer& optimizer);

/// The step size a fraction `progress` (clamped to [0, 1]) along a cosine from `peak` down to
/// `end`: the cosine schedules of both trainers.
inline double CosineRate(double peak, double end, double progress) {
  const double x = std::min(1.0, std::max(0.0, progress));
  return end + 0.5 * (peak - end) * (1 + std::cos(M_PI * x));
}

}  // namespace refold::nn
