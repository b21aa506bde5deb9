#pragma once
// Configuration of the shape-transition net (paper §V-B; docs/predictor.md).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace refold::predict {

/// How the LSTM's initial state is taken from the latent encoding h_i (the paper initializes
/// "the internal state (i.e., activation values) of all layers" with it).
enum class InitState {
  kHidden,  ///< h0 of every layer = latent, c0 = 0
  kCell,    ///< c0 of every layer = latent, h0 = 0
  kBoth,    ///< h0 = c0 = latent in every layer (our default: the memory starts with the shape)
};

struct PredictorConfig {
  std::string preset = "paper";  ///< name, informational
  /// Encoder convolutions on the 32x32 grid (channels, kernels, strides; no padding). The
  /// decoder mirrors them with transposed convolutions whose output padding restores each size.
  std::vector<int> channels{64, 128, 256};
  std::vector<int> kernels{3, 3, 5};
  std::vector<int> strides{2, 3, 1};
  /// Latent size: the encoder's dense output, the LSTM's units per layer, the decoder's input.
  int latent = 256;
  int lstm_layers = 10;  ///< LSTM layers (>= 1)
  InitState init_state = InitState::kBoth;
  /// LSTM input = motion in normalized units per frame times this. Per-frame motions are about
  /// 0.01 normalized units; the scale brings them to O(1) for the LSTM's gates.
  double motion_scale = 50.0;
  /// Output = decoder output + the input shape's xyz: the decoder predicts the change since s_i
  /// (our addition, `refold train predictor --residual`; the paper decodes shapes directly).
  /// Starts training at the "nothing moves" baseline instead of from noise: ahead for the first
  /// ~8 epochs on our data, then overtaken by direct decoding (docs/predictor.md).
  bool residual = false;
  /// LSTM input = [motion * motion_scale, displacement so far (cumulative sum of the motions,
  /// normalized units)]: 12 inputs instead of 6, so the LSTM need not integrate ~130 motions to
  /// know where the hands are (our addition, `--cumulative`; an experiment, docs/predictor.md).
  bool cumulative_input = false;
  /// Predict in a frame turned about z so that the window's total hand displacement points
  /// along +x, and turn the prediction back (our addition, `--canonical`): the net need not
  /// learn that a fold towards any direction is the same fold rotated (docs/predictor.md).
  bool canonical_heading = false;
  /// Decoder: "transposed" (the paper's: dense + transposed convolutions decode the shape from
  /// the latent) or "vertex" (our addition, preset `vertex`, docs/predictor.md): the latent
  /// drives a coarse map (dense -> map_size^2 x map_channels, one 3x3 convolution, bilinear
  /// upsampling to 32x32), and per-vertex layers combine it with the start shape, the grasp
  /// flags, the grid (u, v), the encoder's feature maps (skip connections), and for each hand
  /// the offset hand(t) - s_i,v and the grid distance to the grasped vertex; the output is
  /// s_i + the per-vertex change.
  std::string decoder = "transposed";
  int map_channels = 32;   ///< vertex decoder: channels of the latent's coarse map
  int map_size = 8;        ///< vertex decoder: side of the coarse map (upsampled to 32)
  int vertex_hidden = 64;  ///< vertex decoder: width of the per-vertex layers
  int vertex_layers = 2;   ///< vertex decoder: per-vertex hidden layers (>= 1)
  bool skip = true;        ///< vertex decoder: the encoder's feature maps feed every vertex
  /// The recurrent state: "lstm" (the paper's: one latent vector of `latent` units per layer)
  /// or "conv" (our addition, preset `grid`, docs/predictor.md): a convolutional LSTM whose state
  /// is the vertex decoder's coarse map itself, map_channels x map_size x map_size, laid out on
  /// the cloth's grid. Its initial state is the start shape through stride-2 convolutions; each
  /// frame's input is the motions (shared by all cells) and, per cell, the offset of each hand
  /// from the cell's start position; the recurrence is a 3x3 convolution of the state. With
  /// "conv" the paper's encoder, `latent`, `lstm_layers` and `channels` are unused.
  std::string recurrent = "lstm";

  /// The paper's net: convs 64/128/256, kernels 3/3/5, strides 2/3/1 (32 -> 15 -> 5 -> 1),
  /// dense 256, LSTM 10 x 256.
  static PredictorConfig Paper();
  /// A net that trains on a 2-core CPU: convs 32/64/128, dense 128, LSTM 2 x 128.
  static PredictorConfig Compact();
  /// Compact's encoder and LSTM (cumulative input, canonical heading) with the per-vertex
  /// decoder (decoder "vertex"; our addition, docs/predictor.md).
  static PredictorConfig Vertex();
  /// Vertex() with the convolutional LSTM on the grid (recurrent "conv", 16 x 8 x 8 state, no
  /// skip connections; our addition, docs/predictor.md).
  static PredictorConfig Grid();
  /// Tiny sizes for tests.
  static PredictorConfig Tiny();
  /// Paper(), Compact(), Vertex(), Grid() or Tiny() by name; std::invalid_argument otherwise.
  static PredictorConfig Preset(const std::string& name);

  /// Throws std::invalid_argument naming the field and the rule.
  void Validate() const;
  /// Spatial sizes along the encoder: {32, 15, 5, 1} for the paper preset.
  std::vector<int> EncoderSizes() const;
  bool vertex_decoder() const { return decoder == "vertex"; }
  bool grid_state() const { return recurrent == "conv"; }
  /// Elements of the recurrent state the decoder reads per frame: latent, or the grid state's
  /// map_channels * map_size^2.
  int StateSize() const;

  nlohmann::json ToJson() const;
  /// Throws InputError on missing or malformed fields (a model.json that is not ours).
  static PredictorConfig FromJson(const nlohmann::json& j);
};

std::string ToString(InitState s);
InitState InitStateFromString(const std::string& s);

}  // namespace refold::predict
