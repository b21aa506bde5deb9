#pragma once
// The shape-transition net of paper §V-B: encoder (convolutions + dense, tanh) -> latent h_i ->
// LSTM state; the LSTM runs over the per-frame hand motions; its last layer's hidden states are
// decoded (dense + transposed convolutions, linear output) into shapes.
//
// Tensor layouts (all float32 or all float64, CPU):
//   shape   [B, 1024, 5]  per vertex (index 32*i + j): x, y, z in normalized units in the
//                         manipulation's frame, q_r (held by hand 0), q_l (held by hand 1)
//   motions [B, T, 6]     per frame f: hand 0 (dx, dy, dz), hand 1 (dx, dy, dz), normalized
//                         units; zero for a hand that holds nothing and in settle frames
//   output  [B, F, 1024, 3] the shapes s_{i+1+f} for the F requested frames f (0-based: frame f is
//                         the shape after motion f)

#include <torch/torch.h>

#include <vector>

#include "predict/config.h"

namespace refold::predict {

/// Lets glibc's malloc keep freed blocks of up to 32 MiB for reuse instead of returning them to
/// the system (mallopt: mmap threshold 32 MiB, trim threshold 1 GiB, top pad 64 MiB). On this
/// VM a fresh mapping's page faults made each elementwise op on a 32 MiB tensor ~20x slower
/// (tanh of 8.4 M floats: 182 ms against 31 ms; docs/predictor.md). Called by the predictor's
/// commands before any tensor is made; harmless to call twice.
void ReuseFreedMemory();

/// Bilinear upsampling (corners aligned) of [..., n, n] maps to [..., 32, 32], as two small
/// matrix products (the same numbers as torch's bilinear interpolate, several times faster on
/// this CPU for the vertex decoder's maps).
torch::Tensor UpsampleToGrid(const torch::Tensor& maps);

constexpr int kShapeChannels = 5;   ///< x, y, z, q_r, q_l
constexpr int kMotionInputs = 6;    ///< hand 0 xyz, hand 1 xyz

class ShapeNetImpl : public torch::nn::Module {
 public:
  /// Validates `config` (std::invalid_argument) and builds the layers (default init).
  explicit ShapeNetImpl(const PredictorConfig& config);

  const PredictorConfig& config() const { return config_; }

  /// [B, 1024, 5] -> latent [B, L].
  torch::Tensor Encode(const torch::Tensor& shape);
  /// The latent and the encoder's convolution outputs whose side is > 1 ([B, C_l, n_l, n_l],
  /// the vertex decoder's skip connections).
  struct Encoding {
    torch::Tensor latent;
    std::vector<torch::Tensor> maps;
  };
  Encoding EncodeMaps(const torch::Tensor& shape);
  /// Latent sequence [B, T, L] (last LSTM layer's hidden state after each motion) from the
  /// initial latent [B, L] and motions [B, T, 6]. With the grid state (config.grid_state())
  /// L = StateSize(), the state maps flattened, and `shape` [B, 1024, 5] is required: each
  /// cell's input holds the hands' offsets from its start position.
  torch::Tensor Latents(const torch::Tensor& latent0, const torch::Tensor& motions,
                        const torch::Tensor& shape = {});
  /// [N, L] -> shapes [N, 1024, 3] (transposed decoder only: the vertex decoder needs the
  /// start shape and the hands, DecodeAt).
  torch::Tensor Decode(const torch::Tensor& latents);
  /// Decodes the frames `idx` [B, F] (int64, per example) of a rollout: `shape` [B, 1024, 5]
  /// and `motions` [B, T, 6] as the net saw them (canonical frame when the config says so),
  /// `enc` of that shape, `latents` [B, T, L] from Latents. Returns [B, F, 1024, 3] in the same
  /// frame. Works for both decoders. With `vertices` (int64 [K], grid indices) only those
  /// vertices are decoded: [B, F, K, 3], the same numbers as the full decode's columns (the
  /// vertex decoder computes only them, so a training loss on K of 1024 costs ~K/1024).
  torch::Tensor DecodeAt(const torch::Tensor& shape, const Encoding& enc,
                         const torch::Tensor& motions, const torch::Tensor& latents,
                         const torch::Tensor& idx, const torch::Tensor& vertices = {});
  /// Latents [B, F, L] -> shapes [B, F, 1024, 3]; adds the input xyz of `shape` [B, 1024, 5]
  /// when the config is residual.
  torch::Tensor DecodeFrames(const torch::Tensor& shape, const torch::Tensor& latents);
  /// The inputs turned into the canonical heading frame (config.canonical_heading): rotated
  /// about z so that the window's total hand displacement (XY, both hands) points along +x.
  /// `heading` [B, 2] holds (cos, sin) of that direction; without the option the inputs pass
  /// through unchanged and `heading` is undefined.
  struct Canonical {
    torch::Tensor shape, motions, heading;
  };
  Canonical ToCanonical(const torch::Tensor& shape, const torch::Tensor& motions) const;
  /// Shapes [B, F, 1024, 3] predicted in the canonical frame back to the caller's frame.
  torch::Tensor FromCanonical(const torch::Tensor& shapes, const torch::Tensor& heading) const;
  /// Encode, run the LSTM over all T motions, decode only `frames` (all T when empty).
  /// Returns [B, F, 1024, 3]. No input checks (see Predictor for the checked API).
  torch::Tensor forward(const torch::Tensor& shape, const torch::Tensor& motions,
                        const std::vector<int64_t>& frames = {});

  /// Number of parameters.
  int64_t ParameterCount() const;

 private:
  PredictorConfig config_;
  std::vector<int> sizes_;  // encoder spatial sizes
  torch::nn::ModuleList enc_convs_{nullptr}, dec_convs_{nullptr};
  torch::nn::Linear enc_dense_{nullptr}, dec_dense_{nullptr};
  torch::nn::LSTM lstm_{nullptr};
  // vertex decoder
  torch::nn::Linear map_dense_{nullptr}, vertex_static_{nullptr}, vertex_dynamic_{nullptr},
      vertex_out_{nullptr};
  torch::nn::Conv2d map_conv_{nullptr}, map_proj_{nullptr};
  torch::nn::ModuleList vertex_hidden_{nullptr};
  torch::Tensor uv_;  // [1024, 2] grid coordinates (u, v) in [-1, 1], a buffer
  // grid state: stride-2 convolutions from the start shape to the initial state; the cell's
  // input layers (motions shared by all cells, per-cell hand offsets) and its 3x3 recurrence
  torch::nn::ModuleList state_enc_{nullptr};
  torch::nn::Linear cell_motion_{nullptr}, cell_hands_{nullptr};
  torch::nn::Conv2d cell_recurrent_{nullptr};
  void BuildGridState();
  void BuildEncoderAndLstm();
  void BuildVertexDecoder();
  void BuildTransposedDecoder();
  torch::Tensor GridLatents(const torch::Tensor& state0, const torch::Tensor& motions,
                            const torch::Tensor& shape);
  // GridLatents' recurrence without autograd (inference): h and c [B, C, n, n] from the state
  torch::Tensor GridRecurrenceNoGrad(const std::vector<torch::Tensor>& frames, torch::Tensor h,
                                     torch::Tensor c);
  torch::Tensor DecodeVertex(const torch::Tensor& shape, const Encoding& enc,
                             const torch::Tensor& latents, const torch::Tensor& cumulative,
                             const torch::Tensor& vertices);
};
TORCH_MODULE(ShapeNet);

}  // namespace refold::predict
