#include "estimate/vtm.h"

#include <cmath>
#include <stdexcept>

#include "core/error.h"
#include "core/json_int.h"
#include "core/normalize.h"
#include "core/symmetry.h"
#include "nn/checkpoint.h"

namespace refold::estimate {

void VtmConfig::Validate() const {
  if (hidden.empty()) throw std::invalid_argument("VtmConfig.hidden must name at least one layer");
  for (int h : hidden) {
    if (h < 1 || h > 65536) throw std::invalid_argument("VtmConfig.hidden widths must be in [1, 65536]");
  }
  if (storage != "float16" && storage != "float32")
    throw std::invalid_argument("VtmConfig.storage must be \"float16\" or \"float32\"");
  if (!(init_fan_in >= 1.0) || !std::isfinite(init_fan_in))
    throw std::invalid_argument("VtmConfig.init_fan_in must be finite and >= 1");
  if (encoder != "dense" && encoder != "conv")
    throw std::invalid_argument("VtmConfig.encoder must be \"dense\" or \"conv\"");
  if (encoder == "conv") {
    if (conv_channels.empty() || conv_channels.size() > 5)
      throw std::invalid_argument("VtmConfig.conv_channels must name 1 to 5 convolutions");
    for (int c : conv_channels) {
      if (c < 1 || c > 4096)
        throw std::invalid_argument("VtmConfig.conv_channels must be in [1, 4096]");
    }
  }
}

VtmConfig VtmConfig::Paper() {
  VtmConfig c;
  c.preset = "paper";
  c.hidden = {4096, 4096, 4096, 4096};
  c.storage = "float16";
  return c;
}

VtmConfig VtmConfig::Compact() {
  VtmConfig c;
  c.preset = "compact";
  c.hidden = {384, 768, 768};
  c.storage = "float16";
  return c;
}

VtmConfig VtmConfig::Conv() {
  VtmConfig c = Compact();
  c.preset = "conv";
  c.encoder = "conv";
  return c;
}

VtmConfig VtmConfig::FromPreset(const std::string& name) {
  if (name == "paper") return Paper();
  if (name == "compact") return Compact();
  if (name == "conv") return Conv();
  if (name == "tiny") {  // tests and smoke runs only
    VtmConfig c;
    c.preset = "tiny";
    c.hidden = {16, 16};
    return c;
  }
  throw std::invalid_argument("unknown VtM preset '" + name +
                              "' (expected paper, compact, conv or tiny)");
}

nlohmann::json VtmConfig::ToJson() const {
  nlohmann::json j = {{"preset", preset},
                      {"hidden", hidden},
                      {"storage", storage},
                      {"init_fan_in", init_fan_in},
                      {"canonical_heading", canonical_heading},
                      {"hint_inputs", hint_inputs},
                      {"inputs", kVtmInputs},
                      {"outputs", kVtmOutputs}};
  // absent: the dense input layer (model files without the field load unchanged)
  if (encoder != "dense") {
    j["encoder"] = encoder;
    j["conv_channels"] = conv_channels;
  }
  return j;
}

VtmConfig VtmConfig::FromJson(const nlohmann::json& j) {
  VtmConfig c;
  try {
    c.preset = j.value("preset", "custom");
    // range-checked as read: get<int>() would narrow a width of 10^12 to a small int
    c.hidden = JsonInts(j.at("hidden"), 1, 65536, 16, "VtM config: hidden");
    c.storage = j.value("storage", "float32");
    c.init_fan_in = j.value("init_fan_in", 256.0);
    c.canonical_heading = j.value("canonical_heading", false);
    c.hint_inputs = j.value("hint_inputs", false);
    c.encoder = j.value("encoder", "dense");
    if (c.encoder == "conv")
      c.conv_channels = JsonInts(j.at("conv_channels"), 1, 4096, 5, "VtM config: conv_channels");
    if (j.value("inputs", kVtmInputs) != kVtmInputs || j.value("outputs", kVtmOutputs) != kVtmOutputs)
      throw InputError("VtM config: inputs/outputs must be 32768/6144");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("VtM config: missing or malformed field (") + e.what() + ")");
  }
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("VtM config: ") + e.what());
  }
  return c;
}

long VtmConfig::ParameterCount() const {
  long n = hidden[0];
  if (encoder == "conv") {
    long in = kVoxels;
    for (int c : conv_channels) {
      n += in * c * 9 + c;
      in = c;
    }
    n += in * ConvMapSide() * ConvMapSide() * hidden[0];
  } else {
    n += static_cast<long>(kVtmInputs) * hidden[0];
  }
  if (hint_inputs) n += static_cast<long>(perception::kVtmHints) * hidden[0];
  for (size_t i = 1; i < hidden.size(); ++i) n += static_cast<long>(hidden[i - 1]) * hidden[i] + hidden[i];
  n += static_cast<long>(hidden.back()) * kVtmOutputs + kVtmOutputs;
  return n;
}

SparseVoxels ToSparse(const std::vector<const VoxelGrid*>& grids) {
  std::vector<int64_t> idx, off;
  off.reserve(grids.size());
  for (const VoxelGrid* g : grids) {
    off.push_back(static_cast<int64_t>(idx.size()));
    for (int k = 0; k < kVtmInputs; ++k) {
      if (g->data[k]) idx.push_back(k);
    }
  }
  SparseVoxels s;
  s.indices = torch::tensor(idx, torch::kInt64);
  if (idx.empty()) s.indices = torch::zeros({0}, torch::kInt64);
  s.offsets = torch::tensor(off, torch::kInt64);
  return s;
}

SparseVoxels ToSparse(const VoxelGrid& grid) { return ToSparse(std::vector<const VoxelGrid*>{&grid}); }

torch::Tensor HintTensor(const std::vector<perception::VtmHints>& hints) {
  torch::Tensor t = torch::empty({static_cast<int64_t>(hints.size()), perception::kVtmHints});
  for (size_t b = 0; b < hints.size(); ++b) {
    std::copy_n(hints[b].data(), perception::kVtmHints, t[b].data_ptr<float>());
  }
  return t;
}

torch::Tensor ToDense(const std::vector<const VoxelGrid*>& grids) {
  torch::Tensor t = torch::zeros({static_cast<int64_t>(grids.size()), kVtmInputs});
  auto a = t.accessor<float, 2>();
  for (size_t b = 0; b < grids.size(); ++b) {
    for (int k = 0; k < kVtmInputs; ++k) a[b][k] = grids[b]->data[k];
  }
  return t;
}

VtmNetImpl::VtmNetImpl(const VtmConfig& config) : config_(config) {
  config_.Validate();
  const int h0 = config_.hidden[0];
  const double bound = 1.0 / std::sqrt(config_.init_fan_in);
  if (config_.encoder == "conv") {
    int in = kVoxels;
    for (size_t i = 0; i < config_.conv_channels.size(); ++i) {
      const int c = config_.conv_channels[i];
      convs_.push_back(register_module(
          "conv" + std::to_string(i + 1),
          torch::nn::Conv2d(torch::nn::Conv2dOptions(in, c, 3).stride(2).padding(1))));
      in = c;
    }
    const int side = config_.ConvMapSide();
    conv_out_ = register_module(
        "conv_out", torch::nn::Linear(torch::nn::LinearOptions(in * side * side, h0).bias(false)));
  } else {
    input_weight =
        register_parameter("input_weight", torch::empty({kVtmInputs, h0}).uniform_(-bound, bound));
  }
  input_bias = register_parameter("input_bias", torch::empty({h0}).uniform_(-bound, bound));
  if (config_.hint_inputs) {
    hint_weight = register_parameter("hint_weight", torch::zeros({perception::kVtmHints, h0}));
  }
  int prev = h0;
  for (size_t i = 1; i <= config_.hidden.size(); ++i) {
    const int width = i < config_.hidden.size() ? config_.hidden[i] : kVtmOutputs;
    layers_.push_back(register_module("layer" + std::to_string(i), torch::nn::Linear(prev, width)));
    prev = width;
  }
}

torch::Tensor SampleOfEachIndex(const SparseVoxels& v) {
  const int64_t n = v.indices.size(0);
  torch::Tensor ends = torch::cat({v.offsets.slice(0, 1), torch::full({1}, n, torch::kInt64)});
  return torch::repeat_interleave(torch::arange(v.batch(), torch::kInt64), ends - v.offsets);
}

torch::Tensor SparseToDense(const SparseVoxels& v) {
  const int64_t b = v.batch();
  torch::Tensor dense = torch::zeros({b * kVtmInputs});
  if (v.indices.size(0) > 0) {
    dense.index_fill_(0, v.indices + SampleOfEachIndex(v) * kVtmInputs, 1.0);
  }
  return dense.view({b, kVtmInputs});
}

torch::Tensor VtmNetImpl::ConvFirstLayer(const torch::Tensor& x, const torch::Tensor& hints) {
  // [B, x, y, z] -> [B, z, x, y]: the height bins are the image's channels
  torch::Tensor h = x.view({-1, kVoxels, kVoxels, kVoxels}).permute({0, 3, 1, 2}).contiguous();
  for (auto& conv : convs_) h = torch::relu(conv->forward(h));
  torch::Tensor a = conv_out_->forward(h.flatten(1)) + input_bias;
  if (hint_weight.defined() && hints.defined()) a = a + hints.mm(hint_weight);
  return a;
}

torch::Tensor VtmNetImpl::FirstLayerSparse(const SparseVoxels& v) {
  if (v.batch() == 0) throw std::invalid_argument("VtmNet: empty batch");
  if (config_.encoder == "conv") return ConvFirstLayer(SparseToDense(v), v.hints);
  auto bag = torch::embedding_bag(input_weight, v.indices, v.offsets, /*scale_grad_by_freq=*/false,
                                  /*mode=sum*/ 0, /*sparse=*/true);
  torch::Tensor a = std::get<0>(bag) + input_bias;
  if (hint_weight.defined() && v.hints.defined()) a = a + v.hints.mm(hint_weight);
  return a;
}

torch::Tensor VtmNetImpl::FirstLayerDense(const torch::Tensor& x, const torch::Tensor& hints) {
  if (config_.encoder == "conv") return ConvFirstLayer(x, hints);
  torch::Tensor a = torch::addmm(input_bias, x, input_weight);
  if (hint_weight.defined() && hints.defined()) a = a + hints.mm(hint_weight);
  return a;
}

VtmOutput VtmNetImpl::Head(torch::Tensor a) {
  torch::Tensor h = torch::tanh(a);
  for (size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i + 1 < layers_.size()) h = torch::tanh(h);
  }
  h = h.view({-1, kVertices, 6});
  VtmOutput out;
  out.mu = h.slice(2, 0, 3);
  out.sigma = torch::elu(h.slice(2, 3, 6)) + 1.05;
  return out;
}

VtmOutput VtmNetImpl::Forward(const SparseVoxels& v) { return Head(FirstLayerSparse(v)); }
VtmOutput VtmNetImpl::ForwardDense(const torch::Tensor& x, const torch::Tensor& hints) {
  return Head(FirstLayerDense(x, hints));
}

torch::Tensor SymmetryTable() {
  static const torch::Tensor table = [] {
    torch::Tensor t = torch::empty({kSymmetries, kVertices}, torch::kInt64);
    auto a = t.accessor<int64_t, 2>();
    for (int k = 0; k < kSymmetries; ++k) {
      const Permutation& p = Symmetry(k);
      for (int v = 0; v < kVertices; ++v) a[k][v] = p[v];
    }
    return t;
  }();
  return table;
}

torch::Tensor LabelingNll(const VtmOutput& out, const torch::Tensor& target, double beta) {
  const int64_t b = target.size(0);
  // target_k[v] = target[perm_k[v]] (ApplySymmetry), all 8 at once: [B, 8, 1024, 3]
  torch::Tensor t = target.index_select(1, SymmetryTable().view({-1})).view({b, kSymmetries, kVertices, 3});
  torch::Tensor inv = 1.0 / out.sigma;                                    // [B, 1024, 3]
  torch::Tensor log_sigma = out.sigma.log();
  if (beta > 0) {
    const torch::Tensor w = out.sigma.detach().pow(beta);
    inv = inv * w;
    log_sigma = log_sigma * w;
  }
  torch::Tensor quad = ((t - out.mu.unsqueeze(1)).pow(2) * inv.unsqueeze(1)).sum({2, 3});  // [B, 8]
  torch::Tensor logs = log_sigma.sum({1, 2}).unsqueeze(1);                // [B, 1]
  return 0.5 * (quad + logs);
}

torch::Tensor MinLabelingNll(const VtmOutput& out, const torch::Tensor& target, torch::Tensor* best,
                             double beta) {
  auto [values, indices] = LabelingNll(out, target, beta).min(1);
  if (best) *best = indices;
  return values;
}

GaussianMesh ToGaussianMesh(const VtmOutput& out, int64_t b) {
  GaussianMesh g;
  g.mu.resize(kVertices, 3);
  g.sigma.resize(kVertices, 3);
  torch::Tensor mu = out.mu[b].detach().to(torch::kFloat).contiguous();
  torch::Tensor sigma = out.sigma[b].detach().to(torch::kFloat).contiguous();
  std::copy_n(mu.data_ptr<float>(), kVertices * 3, g.mu.data());
  std::copy_n(sigma.data_ptr<float>(), kVertices * 3, g.sigma.data());
  return g;
}

VtmModel VtmModel::Load(const std::string& dir) {
  nn::ModelInfo info = nn::ReadModelInfo(dir, "vtm");
  VtmConfig config;
  try {
    config = VtmConfig::FromJson(info.config);
  } catch (const InputError& e) {
    throw InputError(dir + "/model.json: " + e.what());
  }
  // a config whose weights model.pt cannot hold is refused before the net is allocated
  nn::CheckWeightsFit(dir, static_cast<double>(config.ParameterCount()),
                      config.storage == "float16" ? 2 : 4, false);
  VtmNet net(config);
  nn::LoadWeights(dir, *net);
  return VtmModel(net);
}

GaussianMesh VtmModel::Predict(const VoxelGrid& grid, const perception::VtmHints* hints) const {
  return PredictBatch({&grid}, hints ? std::vector<perception::VtmHints>{*hints}
                                     : std::vector<perception::VtmHints>{})
      .front();
}

std::vector<GaussianMesh> VtmModel::PredictBatch(
    const std::vector<const VoxelGrid*>& grids,
    const std::vector<perception::VtmHints>& hints) const {
  if (!hints.empty() && hints.size() != grids.size()) {
    throw std::invalid_argument("VtmModel::PredictBatch: one hint row per grid");
  }
  torch::NoGradGuard no_grad;
  SparseVoxels v = ToSparse(grids);
  if (!hints.empty()) v.hints = HintTensor(hints);
  VtmOutput out = net_->Forward(v);
  std::vector<GaussianMesh> meshes;
  for (size_t b = 0; b < grids.size(); ++b) meshes.push_back(ToGaussianMesh(out, b));
  return meshes;
}

void SaveVtmModel(const std::string& dir, const VtmNet& net, const std::string& dataset_id,
                  const nlohmann::json& training) {
  nn::ModelInfo info;
  info.kind = "vtm";
  info.config = net->config().ToJson();
  info.normalization = {{"scale_per_meter", kNormScale},
                        {"centre", "xy bounding box of the input points"},
                        {"voxels", "x, y in [-1, 1), z_b = tanh(3 z) in [0, 1), 32 bins each"},
                        {"sigma", "variances, ELU + 1.05"}};
  info.dataset_id = dataset_id;
  info.training = training;
  if (net->config().storage == "float32") {
    nn::SaveModel(dir, *net, info);
    return;
  }
  VtmNet half(net->config());
  {
    torch::NoGradGuard no_grad;
    auto src = net->named_parameters();
    for (auto& p : half->named_parameters()) p.value().copy_(src[p.key()]);
  }
  half->to(torch::kHalf);
  nn::SaveModel(dir, *half, info);
}

}  // namespace refold::estimate
