#pragma once
// The checked, user-facing side of the shape-transition net: a loaded model (model folder =
// model.pt + model.json, kind "predictor"), input preparation in the per-manipulation frame
// (DESIGN.md: core ManipulationFrame; hand 0 = q_r = LSTM inputs 0-2), and the rollout API the
// trajectory corrector calls: a batch of candidate motion sequences in one call, only the
// requested frames decoded, and the gradient of a loss on the outcome w.r.t. the motions.

#include <torch/torch.h>

#include <Eigen/Dense>
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.h"
#include "core/normalize.h"
#include "nn/checkpoint.h"
#include "predict/net.h"

namespace refold::predict {

/// Per-frame motions of both hands (world meters or normalized units, as named by the caller).
using HandMotions = std::vector<std::array<Eigen::Vector3d, 2>>;

/// The net's input for one shape: [1, 1024, 5] (xyz in normalized units + q_r, q_l) from a mesh
/// already in the normalized frame and the vertex held by each hand (-1: none).
torch::Tensor ShapeInput(const Points& normalized_mesh, const std::array<int, 2>& grasped,
                         torch::Dtype dtype = torch::kFloat32);

/// A [1024, 3] tensor (any floating dtype) as a mesh, and a mesh as a [1024, 3] tensor of
/// `dtype` (a copy).
Points TensorToPoints(const torch::Tensor& t);
torch::Tensor PointsToTensor(const Points& p, torch::Dtype dtype = torch::kFloat32);

/// [1, T, 6] from per-frame motions (already normalized), followed by `settle_frames` zero rows.
torch::Tensor MotionInput(const HandMotions& normalized_motions, int settle_frames = 0,
                          torch::Dtype dtype = torch::kFloat32);

/// Throws InputError unless `shape` is [B, 1024, 5] and finite.
void CheckShapeTensor(const torch::Tensor& shape, const std::string& what = "shape");
/// Throws InputError unless `motions` is [B, T, 6] with T >= 1 and finite.
void CheckMotionTensor(const torch::Tensor& motions, const std::string& what = "motions");

/// d(loss)/d(motions) and the outcome of one batched rollout.
struct OutcomeGradient {
  torch::Tensor loss;     ///< [B] per-candidate loss
  torch::Tensor outcome;  ///< [B, 1024, 3] the final shape (detached)
  torch::Tensor grad;     ///< [B, T, 6] gradient of loss[b] w.r.t. motions[b]
};

/// Loss on the predicted final shapes [B, 1024, 3] and the motions [B, T, 6] (the corrector's
/// trajectory-length term needs them), returning one value per candidate, [B].
using OutcomeLoss =
    std::function<torch::Tensor(const torch::Tensor& outcome, const torch::Tensor& motions)>;

class Predictor {
 public:
  /// A freshly initialized net (seeded through torch::manual_seed by the caller).
  explicit Predictor(const PredictorConfig& config);
  /// Loads a model folder; InputError when it is missing, truncated, foreign, not a predictor,
  /// or its config does not match its weights.
  static Predictor Load(const std::string& dir);
  /// Writes a model folder (kind "predictor"; `info.config` is filled in from the net).
  void Save(const std::string& dir, nn::ModelInfo info) const;

  const PredictorConfig& config() const { return net_->config(); }
  ShapeNet& net() { return net_; }
  const nn::ModelInfo& info() const { return info_; }
  /// Converts the weights (kFloat64 for gradient checks).
  void To(torch::Dtype dtype);
  torch::Dtype dtype() const;

  /// Predicted shapes [B, F, 1024, 3] for the requested frames (0-based; frame f is the shape
  /// after motion f; empty = every frame). `shape` is [B, 1024, 5] or [1, 1024, 5] (broadcast
  /// over the B candidates of `motions` [B, T, 6]). Inference mode (no autograd) unless
  /// `motions` requires grad. InputError on bad shapes, NaN, or frames out of range.
  torch::Tensor Rollout(const torch::Tensor& shape, const torch::Tensor& motions,
                        const std::vector<int64_t>& frames = {}) const;
  /// The final shape [B, 1024, 3] (only the last frame is decoded).
  torch::Tensor Final(const torch::Tensor& shape, const torch::Tensor& motions) const;
  /// One forward + backward pass: per-candidate loss on the final shape and its gradient w.r.t.
  /// the motions. The net's own parameter gradients are not accumulated.
  OutcomeGradient FinalGradient(const torch::Tensor& shape, const torch::Tensor& motions,
                                const OutcomeLoss& loss) const;

  /// World-frame convenience (`refold predict`): the manipulation frame of `mesh` (world,
  /// meters), hand `grasped` vertices, per-frame world motions (meters) plus `settle_frames`
  /// zeros; returns the predicted world meshes of the requested frames (all when `all_frames`,
  /// else only the last). InputError on NaN, bad grasp indices, or motions for a hand that
  /// holds nothing.
  std::vector<Points> PredictWorld(const Points& mesh, const std::array<int, 2>& grasped,
                                   const HandMotions& world_motions, int settle_frames,
                                   bool all_frames) const;

  /// The corrector's gradient in the world frame (the Python `Predictor.gradient`): the same
  /// inputs as PredictWorld and a `goal` mesh (world); loss = the mean squared difference of the
  /// predicted final shape and the goal in normalized units, the outcome (world) and d loss /
  /// d world_motions (per meter, one row per given motion frame). Same errors as PredictWorld.
  struct WorldGradient {
    double loss = 0;
    Points outcome;
    HandMotions grad;
  };
  WorldGradient GradientWorld(const Points& mesh, const std::array<int, 2>& grasped,
                              const HandMotions& world_motions, int settle_frames,
                              const Points& goal) const;

 private:
  /// PredictWorld's and GradientWorld's inputs: the manipulation frame of `mesh`, the shape and
  /// the motion tensors, after their checks.
  struct WorldInputs {
    NormFrame frame;
    torch::Tensor shape, motions;
  };
  WorldInputs PrepareWorld(const Points& mesh, const std::array<int, 2>& grasped,
                           const HandMotions& world_motions, int settle_frames) const;
  torch::Tensor Prepare(const torch::Tensor& shape, int64_t batch) const;
  mutable ShapeNet net_;
  nn::ModelInfo info_;
};

}  // namespace refold::predict
