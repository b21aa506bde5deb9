#pragma once
// The Voxel-to-Mesh net (paper §IV-A-1): an MLP from the flattened 32^3 binary voxel grid to a
// 32x32x6 probabilistic mesh (per vertex mu_x, mu_y, mu_z linear, sigma_x, sigma_y, sigma_z =
// ELU + 1.05, variances), tanh hidden layers. The input is binary and sparse, so the first layer
// has a fast path: its output is the sum of the weight rows of the occupied voxels plus the bias
// (torch::embedding_bag, mode sum), equal to the dense layer, with gradients flowing to the
// weight rows used (as a sparse gradient).
//
// Voxel flat index: (x * 32 + y) * 32 + z (core VoxelGrid order); output vertex v = 32 i + j.

#include <torch/torch.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/voxel.h"
#include "estimate/gaussian_mesh.h"
#include "perception/voxel_input.h"

namespace refold::estimate {

constexpr int kVtmInputs = kVoxels * kVoxels * kVoxels;  ///< 32768
constexpr int kVtmOutputs = kVertices * 6;                ///< 6144

/// Architecture and storage of a VtM net (model.json "config").
struct VtmConfig {
  std::string preset = "compact";   ///< name, informational ("paper", "compact", "custom")
  std::vector<int> hidden = {384, 768, 768};  ///< hidden layer widths (the first is the sparse layer's)
  std::string storage = "float16";  ///< dtype of model.pt: "float16" or "float32"
  /// Init range of the first layer: U(-b, b), b = 1 / sqrt(init_fan_in); the effective fan-in of
  /// a sparse binary input is its typical occupied count, not 32768.
  double init_fan_in = 256.0;
  /// The input grid is voxelized in the canonical heading frame (perception CanonicalHeading):
  /// the estimator turns the cloud before voxelizing and turns mu, sigma back.
  bool canonical_heading = false;
  /// The first layer also takes the 14 hint inputs (perception MakeVtmHints: the table origin and
  /// the held vertices in the grid's frame) through a [14, hidden[0]] weight (our addition).
  bool hint_inputs = false;
  /// The input layer: "dense" (the paper's: one weight row per voxel) or "conv" (our addition:
  /// the grid as a 32 x 32 image with the 32 height bins as channels, 3x3 convolutions of
  /// stride 2 and ReLU, one per entry of conv_channels, then a dense layer to hidden[0]).
  std::string encoder = "dense";
  std::vector<int> conv_channels = {64, 128, 256};  ///< "conv": output channels per convolution

  /// The side of the conv encoder's last feature map (32 halved per convolution).
  int ConvMapSide() const { return kVoxels >> conv_channels.size(); }

  void Validate() const;
  /// Paper §IV-A-1: four hidden layers of 4096 (~210M parameters, ~840 MB in fp32).
  static VtmConfig Paper();
  /// Fits the repository (<= 40 MB as fp16) and a CPU training budget: 384, 768, 768
  /// (~18.2M parameters, ~36.4 MB as fp16).
  static VtmConfig Compact();
  /// Compact's layers behind the conv encoder (64, 128, 256 channels; ~7.2M parameters).
  static VtmConfig Conv();
  /// "paper", "compact", "conv" or "tiny" (16, 16: tests and smoke runs); std::invalid_argument
  /// otherwise.
  static VtmConfig FromPreset(const std::string& name);
  nlohmann::json ToJson() const;
  /// InputError naming the field when `j` is not a valid config.
  static VtmConfig FromJson(const nlohmann::json& j);
  long ParameterCount() const;
};

/// Per-vertex means and variances, [B, 1024, 3] each.
struct VtmOutput {
  torch::Tensor mu, sigma;
};

/// Occupied voxels of a batch in embedding_bag form: indices (int64, all samples concatenated)
/// and offsets (int64 [B], where each sample's indices start).
struct SparseVoxels {
  torch::Tensor indices, offsets;
  /// float [B, kVtmHints] (MakeVtmHints), or undefined: all zero. Used by nets with hint_inputs.
  torch::Tensor hints;
  int64_t batch() const { return offsets.size(0); }
};

SparseVoxels ToSparse(const std::vector<const VoxelGrid*>& grids);
SparseVoxels ToSparse(const VoxelGrid& grid);
/// [B, kVtmHints] float.
torch::Tensor HintTensor(const std::vector<perception::VtmHints>& hints);
/// Dense [B, 32768] float 0/1 tensor of the grids (the reference path).
torch::Tensor ToDense(const std::vector<const VoxelGrid*>& grids);
/// The same from the sparse form (the conv encoder's input).
torch::Tensor SparseToDense(const SparseVoxels& voxels);
/// The sample each occupied index belongs to, int64 [indices].
torch::Tensor SampleOfEachIndex(const SparseVoxels& voxels);

class VtmNetImpl : public torch::nn::Module {
 public:
  explicit VtmNetImpl(const VtmConfig& config);

  /// The sparse fast path: occupied voxel indices in, VtmOutput out.
  VtmOutput Forward(const SparseVoxels& voxels);
  /// The plain dense path: [B, 32768] float in (and [B, kVtmHints] hints, or undefined).
  VtmOutput ForwardDense(const torch::Tensor& voxels, const torch::Tensor& hints = {});
  /// The first layer's pre-activation both ways ([B, hidden[0]]).
  torch::Tensor FirstLayerSparse(const SparseVoxels& voxels);
  torch::Tensor FirstLayerDense(const torch::Tensor& voxels, const torch::Tensor& hints = {});

  /// Everything after the first layer's pre-activation (tanh, hidden layers, output).
  VtmOutput ForwardFromFirstLayer(const torch::Tensor& first_pre_activation) {
    return Head(first_pre_activation);
  }

  const VtmConfig& config() const { return config_; }
  /// First-layer weight [32768, hidden[0]] (one row per voxel; "dense" encoder only, undefined
  /// for "conv") and bias.
  torch::Tensor input_weight, input_bias;
  /// With hint_inputs: the hints' weight [kVtmHints, hidden[0]], zero at initialization (so a
  /// net started from a model without hints computes what that model did); else undefined.
  torch::Tensor hint_weight;

 private:
  VtmOutput Head(torch::Tensor first_pre_activation);
  /// The conv encoder's pre-activation of hidden[0] from dense [B, 32768] grids.
  torch::Tensor ConvFirstLayer(const torch::Tensor& voxels, const torch::Tensor& hints);
  VtmConfig config_;
  std::vector<torch::nn::Conv2d> convs_;   // "conv" encoder
  torch::nn::Linear conv_out_{nullptr};    // "conv": the flattened last map -> hidden[0]
  std::vector<torch::nn::Linear> layers_;  // hidden[1..], then the output layer
};
TORCH_MODULE(VtmNet);

/// The 8 labelings as an int64 [8, 1024] tensor: row k is core Symmetry(k).
torch::Tensor SymmetryTable();

/// Per-sample NLL sum 1/2 [(t - mu)^2 / sigma + ln sigma] over the 1024 x 3 coordinates for each
/// of the 8 labelings of the target: [B, 8]. `target` is [B, 1024, 3]. With beta > 0, the
/// beta-NLL (Seitzer et al., ICLR 2022): each coordinate's term weighted by sigma^beta, held
/// constant in the gradient, so vertices the net is unsure of keep their share of the gradient.
torch::Tensor LabelingNll(const VtmOutput& out, const torch::Tensor& target, double beta = 0);

/// The paper's eq. 2 per sample: min over labelings of LabelingNll, [B]; `best` (when given)
/// receives the minimizing labeling [B] (int64).
torch::Tensor MinLabelingNll(const VtmOutput& out, const torch::Tensor& target,
                             torch::Tensor* best = nullptr, double beta = 0);

/// A loaded model for inference (eval mode, no grad, float32).
class VtmModel {
 public:
  /// Reads MODEL_DIR (model.json kind "vtm" + model.pt) with every check of nn::ReadModelInfo
  /// and nn::LoadWeights; InputError on a missing, truncated or foreign file or a config that
  /// does not match the weights.
  static VtmModel Load(const std::string& dir);
  explicit VtmModel(VtmNet net) : net_(std::move(net)) { net_->eval(); }

  /// One grid in, the probabilistic mesh (normalized VtM frame) out; `hints` for a net with
  /// hint_inputs (ignored otherwise; none: zeros).
  GaussianMesh Predict(const VoxelGrid& grid, const perception::VtmHints* hints = nullptr) const;
  std::vector<GaussianMesh> PredictBatch(const std::vector<const VoxelGrid*>& grids,
                                         const std::vector<perception::VtmHints>& hints = {}) const;

  const VtmNet& net() const { return net_; }
  const VtmConfig& config() const { return net_->config(); }

 private:
  mutable VtmNet net_;  // torch modules have no const forward
};

/// Converts one sample of a VtmOutput to a GaussianMesh.
GaussianMesh ToGaussianMesh(const VtmOutput& out, int64_t b);

/// Saves `net` as a model folder (model.pt in config.storage dtype + model.json).
void SaveVtmModel(const std::string& dir, const VtmNet& net, const std::string& dataset_id,
                  const nlohmann::json& training);

}  // namespace refold::estimate
