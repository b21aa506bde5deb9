#include "predict/config.h"

#include <cmath>
#include <stdexcept>

#include "core/enum_names.h"
#include "core/error.h"
#include "core/grid.h"
#include "core/json_int.h"

namespace refold::predict {

PredictorConfig PredictorConfig::Paper() { return PredictorConfig{}; }

PredictorConfig PredictorConfig::Compact() {
  PredictorConfig c;
  c.preset = "compact";
  c.channels = {32, 64, 128};
  c.latent = 128;
  c.lstm_layers = 2;
  return c;
}

PredictorConfig PredictorConfig::Vertex() {
  PredictorConfig c = Compact();
  c.preset = "vertex";
  c.cumulative_input = true;
  c.canonical_heading = true;
  c.decoder = "vertex";
  return c;
}

PredictorConfig PredictorConfig::Grid() {
  PredictorConfig c = Vertex();
  c.preset = "grid";
  c.recurrent = "conv";
  c.skip = false;
  c.map_channels = 16;  // a training step 1.3x the vertex preset's; 32 channels: 2x
  return c;
}

PredictorConfig PredictorConfig::Tiny() {
  PredictorConfig c;
  c.preset = "tiny";
  c.channels = {4, 6, 8};
  c.latent = 8;
  c.lstm_layers = 2;
  return c;
}

PredictorConfig PredictorConfig::Preset(const std::string& name) {
  if (name == "paper") return Paper();
  if (name == "compact") return Compact();
  if (name == "vertex") return Vertex();
  if (name == "grid") return Grid();
  if (name == "tiny") return Tiny();
  throw std::invalid_argument("preset must be paper, compact, vertex or grid, got '" + name + "'");
}

std::vector<int> PredictorConfig::EncoderSizes() const {
  std::vector<int> s{kGrid};
  for (size_t l = 0; l < kernels.size() && l < strides.size(); ++l) {
    s.push_back((s.back() - kernels[l]) / strides[l] + 1);
  }
  return s;
}

void PredictorConfig::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("PredictorConfig." + m); };
  if (channels.empty()) fail("channels must not be empty");
  if (kernels.size() != channels.size() || strides.size() != channels.size()) {
    fail("channels, kernels and strides must have the same length");
  }
  int size = kGrid;
  for (size_t l = 0; l < channels.size(); ++l) {
    if (channels[l] < 1) fail("channels[" + std::to_string(l) + "] must be >= 1");
    if (kernels[l] < 1) fail("kernels[" + std::to_string(l) + "] must be >= 1");
    if (strides[l] < 1) fail("strides[" + std::to_string(l) + "] must be >= 1");
    if (kernels[l] > size) {
      fail("kernels[" + std::to_string(l) + "] = " + std::to_string(kernels[l]) +
           " exceeds the input size " + std::to_string(size));
    }
    int out = (size - kernels[l]) / strides[l] + 1;
    // the transposed conv must be able to restore `size` with output padding < stride
    int pad = size - ((out - 1) * strides[l] + kernels[l]);
    if (pad < 0 || pad >= strides[l]) fail("strides/kernels cannot be mirrored exactly");
    size = out;
  }
  if (latent < 1) fail("latent must be >= 1");
  if (lstm_layers < 1) fail("lstm_layers must be >= 1");
  if (!(motion_scale > 0) || !std::isfinite(motion_scale)) fail("motion_scale must be > 0");
  if (decoder != "transposed" && decoder != "vertex") {
    fail("decoder must be transposed or vertex, got '" + decoder + "'");
  }
  if (vertex_decoder()) {
    if (residual) fail("residual: the vertex decoder always outputs s_i + a change");
    if (map_channels < 1) fail("map_channels must be >= 1");
    if (map_size < 1 || map_size > kGrid) fail("map_size must be in [1, 32]");
    if (vertex_hidden < 1) fail("vertex_hidden must be >= 1");
    if (vertex_layers < 1) fail("vertex_layers must be >= 1");
  }
  if (recurrent != "lstm" && recurrent != "conv") {
    fail("recurrent must be lstm or conv, got '" + recurrent + "'");
  }
  if (grid_state()) {
    if (!vertex_decoder()) fail("recurrent: the grid state (conv) needs the vertex decoder");
    if (skip) fail("skip: the grid state (conv) has no encoder feature maps to skip");
    if (map_size < 2 || map_size > kGrid / 2 || kGrid % map_size != 0 ||
        (map_size & (map_size - 1)) != 0) {
      fail(
          "map_size must be 2, 4, 8 or 16 with the grid state (conv): the start shape reaches "
          "it by stride-2 convolutions");
    }
  }
}

int PredictorConfig::StateSize() const {
  return grid_state() ? map_channels * map_size * map_size : latent;
}

std::string ToString(InitState s) {
  static constexpr EnumNames<InitState, 3> kNames = {
      {{InitState::kHidden, "hidden"}, {InitState::kCell, "cell"}, {InitState::kBoth, "both"}}};
  return EnumName(kNames, s);
}

InitState InitStateFromString(const std::string& s) {
  if (s == "hidden") return InitState::kHidden;
  if (s == "cell") return InitState::kCell;
  if (s == "both") return InitState::kBoth;
  throw std::invalid_argument("init_state must be hidden, cell or both, got '" + s + "'");
}

nlohmann::json PredictorConfig::ToJson() const {
  nlohmann::json j = {{"preset", preset},       {"channels", channels},
          {"kernels", kernels},     {"strides", strides},
          {"latent", latent},       {"lstm_layers", lstm_layers},
          {"init_state", ToString(init_state)}, {"motion_scale", motion_scale},
          {"residual", residual},
          {"cumulative_input", cumulative_input},
          {"canonical_heading", canonical_heading},
          {"decoder", decoder},
          {"input", "xyz (normalized, per-manipulation frame) + q_r + q_l per vertex"}};
  if (vertex_decoder()) {
    j["map_channels"] = map_channels;
    j["map_size"] = map_size;
    j["vertex_hidden"] = vertex_hidden;
    j["vertex_layers"] = vertex_layers;
    j["skip"] = skip;
    j["recurrent"] = recurrent;
  }
  return j;
}

PredictorConfig PredictorConfig::FromJson(const nlohmann::json& j) {
  PredictorConfig c;
  try {
    c.preset = j.value("preset", "custom");
    // whole numbers are range-checked as read: get<int>() would narrow 10^12 to a small int
    const int kMax = 65536;
    const std::string w = "predictor config: ";
    c.channels = JsonInts(j.at("channels"), 1, kMax, 16, w + "channels");
    c.kernels = JsonInts(j.at("kernels"), 1, kGrid, 16, w + "kernels");
    c.strides = JsonInts(j.at("strides"), 1, kGrid, 16, w + "strides");
    c.latent = JsonInt(j.at("latent"), 1, kMax, w + "latent");
    c.lstm_layers = JsonInt(j.at("lstm_layers"), 1, 64, w + "lstm_layers");
    c.init_state = InitStateFromString(j.at("init_state").get<std::string>());
    c.motion_scale = j.at("motion_scale").get<double>();
    c.residual = j.value("residual", false);  // absent in models written before the field
    c.cumulative_input = j.value("cumulative_input", false);
    c.canonical_heading = j.value("canonical_heading", false);
    c.decoder = j.value("decoder", "transposed");  // absent in models written before the field
    c.map_channels = JsonInt(j.value("map_channels", nlohmann::json(c.map_channels)), 1, kMax,
                             w + "map_channels");
    c.map_size = JsonInt(j.value("map_size", nlohmann::json(c.map_size)), 1, kGrid, w + "map_size");
    c.vertex_hidden = JsonInt(j.value("vertex_hidden", nlohmann::json(c.vertex_hidden)), 1, kMax,
                              w + "vertex_hidden");
    c.vertex_layers = JsonInt(j.value("vertex_layers", nlohmann::json(c.vertex_layers)), 1, 64,
                              w + "vertex_layers");
    c.skip = j.value("skip", c.skip);
    c.recurrent = j.value("recurrent", c.recurrent);  // absent in models written before the field
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("predictor config: missing or malformed field (") + e.what() +
                     ")");
  }
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("predictor config: ") + e.what());
  }
  return c;
}

}  // namespace refold::predict
