#include "predict/net.h"

#include <malloc.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "core/grid.h"

namespace refold::predict {

void ReuseFreedMemory() {
  mallopt(M_MMAP_MAX, 0);  // no fresh mapping per large tensor: every block from the heap
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 * 1024 * 1024);
}

namespace {

// [32, n]: row o holds the bilinear weights (align corners) of output o on the n inputs
torch::Tensor UpsampleMatrix(int n) {
  auto a = torch::zeros({kGrid, n}, torch::kFloat64);
  for (int o = 0; o < kGrid; ++o) {
    if (n == 1) {
      a[o][0] = 1.0;
      continue;
    }
    double x = static_cast<double>(o) * (n - 1) / (kGrid - 1);
    int i = std::min(static_cast<int>(std::floor(x)), n - 2);
    double f = x - i;
    a[o][i] = 1.0 - f;
    a[o][i + 1] = f;
  }
  return a;
}

}  // namespace

torch::Tensor UpsampleToGrid(const torch::Tensor& maps) {
  static const std::vector<torch::Tensor> matrices = [] {
    std::vector<torch::Tensor> m(kGrid + 1);
    for (int k = 1; k <= kGrid; ++k) m[k] = UpsampleMatrix(k);
    return m;
  }();
  const int64_t n = maps.size(-1);
  if (maps.dim() < 2 || maps.size(-2) != n || n < 1 || n > kGrid) {
    throw std::invalid_argument("UpsampleToGrid: expected [..., n, n] with 1 <= n <= 32");
  }
  // separable: A x A^T per channel, A = [32, n] (5x cheaper than torch's bilinear kernel here)
  auto a = matrices[n].to(maps.scalar_type());
  return torch::matmul(torch::matmul(a, maps), a.t());
}

namespace {

// the recurrence's inputs per frame: the motions, and with cumulative input their running sum
int MotionInputs(const PredictorConfig& c) { return kMotionInputs * (c.cumulative_input ? 2 : 1); }

// [B, T, MotionInputs(c)]: the scaled motions, then (cumulative input) `cumulative`, their
// inclusive running sum
torch::Tensor RecurrentInput(const PredictorConfig& c, const torch::Tensor& motions,
                             const torch::Tensor& cumulative) {
  auto input = motions * c.motion_scale;
  return c.cumulative_input ? torch::cat({input, cumulative}, 2) : input;
}

}  // namespace

ShapeNetImpl::ShapeNetImpl(const PredictorConfig& config) : config_(config) {
  config_.Validate();
  sizes_ = config_.EncoderSizes();
  if (config_.grid_state()) {
    BuildGridState();
  } else {
    BuildEncoderAndLstm();
  }
  if (config_.vertex_decoder()) {
    BuildVertexDecoder();
  } else {
    BuildTransposedDecoder();
  }
}

void ShapeNetImpl::BuildGridState() {
  const int cm = config_.map_channels, inputs = MotionInputs(config_);
  state_enc_ = register_module("state_enc", torch::nn::ModuleList());
  int in = kShapeChannels;
  for (int side = kGrid; side > config_.map_size; side /= 2) {
    const int out = side / 2 == config_.map_size ? cm : 32;
    // kernel 4, stride 2, padding 1 halves the side exactly
    state_enc_->push_back(
        torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 4).stride(2).padding(1)));
    in = out;
  }
  cell_motion_ = register_module("cell_motion", torch::nn::Linear(inputs, 4 * cm));
  cell_hands_ = register_module("cell_hands",
                                torch::nn::Linear(torch::nn::LinearOptions(8, 4 * cm).bias(false)));
  cell_recurrent_ = register_module(
      "cell_recurrent",
      torch::nn::Conv2d(torch::nn::Conv2dOptions(cm, 4 * cm, 3).padding(1).bias(false)));
  {
    // forget gate bias 1 (gates in the order input, forget, cell, output): the state keeps the
    // start shape until the motions say otherwise
    torch::NoGradGuard no_grad;
    cell_motion_->bias.slice(0, cm, 2 * cm).fill_(1.0);
  }
}

void ShapeNetImpl::BuildEncoderAndLstm() {
  const size_t n = config_.channels.size();
  enc_convs_ = register_module("enc_convs", torch::nn::ModuleList());
  int in = kShapeChannels;
  for (size_t l = 0; l < n; ++l) {
    enc_convs_->push_back(torch::nn::Conv2d(
        torch::nn::Conv2dOptions(in, config_.channels[l], config_.kernels[l])
            .stride(config_.strides[l])));
    in = config_.channels[l];
  }
  const int flat = config_.channels.back() * sizes_.back() * sizes_.back();
  enc_dense_ = register_module("enc_dense", torch::nn::Linear(flat, config_.latent));
  lstm_ = register_module(
      "lstm", torch::nn::LSTM(torch::nn::LSTMOptions(MotionInputs(config_), config_.latent)
                                  .num_layers(config_.lstm_layers)
                                  .batch_first(true)));
}

void ShapeNetImpl::BuildVertexDecoder() {
  const size_t n = config_.channels.size();
  const int h = config_.vertex_hidden, cm = config_.map_channels, ms = config_.map_size;
  // the grid state is the coarse map itself; the LSTM's latent is mapped onto it
  if (!config_.grid_state()) {
    map_dense_ = register_module("map_dense", torch::nn::Linear(config_.latent, cm * ms * ms));
  }
  map_conv_ = register_module("map_conv",
                              torch::nn::Conv2d(torch::nn::Conv2dOptions(cm, cm, 3).padding(1)));
  map_proj_ = register_module("map_proj",
                              torch::nn::Conv2d(torch::nn::Conv2dOptions(cm, h, 1).bias(false)));
  // per vertex: xyz, q_r, q_l, u, v, and per hand (grid distance to its vertex, holds one)
  int statics = 3 + 2 + 2 + 4;
  if (config_.skip) {
    for (size_t l = 0; l < n; ++l) {
      if (sizes_[l + 1] > 1) statics += config_.channels[l];
    }
  }
  vertex_static_ = register_module("vertex_static", torch::nn::Linear(statics, h));
  // per hand and frame: hand(t) - s_i,v (3) and its length
  vertex_dynamic_ = register_module("vertex_dynamic",
                                    torch::nn::Linear(torch::nn::LinearOptions(8, h).bias(false)));
  vertex_hidden_ = register_module("vertex_hidden", torch::nn::ModuleList());
  for (int k = 1; k < config_.vertex_layers; ++k) {
    vertex_hidden_->push_back(torch::nn::Linear(h, h));
  }
  vertex_out_ = register_module("vertex_out", torch::nn::Linear(h, 3));
  {
    // start near "nothing moves": small output layer, zero bias
    torch::NoGradGuard no_grad;
    vertex_out_->weight.mul_(0.1);
    vertex_out_->bias.zero_();
  }
  auto uv = torch::zeros({kVertices, 2});
  for (int v = 0; v < kVertices; ++v) {
    uv[v][0] = GeodesicCoord(VertexRow(v));
    uv[v][1] = GeodesicCoord(VertexCol(v));
  }
  uv_ = register_buffer("uv", uv);
}

void ShapeNetImpl::BuildTransposedDecoder() {
  const size_t n = config_.channels.size();
  const int flat = config_.channels.back() * sizes_.back() * sizes_.back();
  dec_dense_ = register_module("dec_dense", torch::nn::Linear(config_.latent, flat));
  dec_convs_ = register_module("dec_convs", torch::nn::ModuleList());
  for (size_t k = 0; k < n; ++k) {
    size_t l = n - 1 - k;  // mirrors encoder layer l: sizes_[l+1] -> sizes_[l]
    int out_ch = l == 0 ? 3 : config_.channels[l - 1];
    int pad = sizes_[l] - ((sizes_[l + 1] - 1) * config_.strides[l] + config_.kernels[l]);
    dec_convs_->push_back(torch::nn::ConvTranspose2d(
        torch::nn::ConvTranspose2dOptions(config_.channels[l], out_ch, config_.kernels[l])
            .stride(config_.strides[l])
            .output_padding(pad)));
  }
  if (config_.residual) {
    // start near "nothing moves": small output layer, zero bias
    torch::NoGradGuard no_grad;
    auto last = (*dec_convs_)[n - 1]->as<torch::nn::ConvTranspose2d>();
    last->weight.mul_(0.1);
    last->bias.zero_();
  }
}

torch::Tensor ShapeNetImpl::Encode(const torch::Tensor& shape) {
  if (config_.grid_state()) return EncodeMaps(shape).latent;
  const int64_t b = shape.size(0);
  // [B, 1024, 5] -> [B, 5, 32, 32] (channel, i, j)
  auto x = shape.reshape({b, kGrid, kGrid, kShapeChannels}).permute({0, 3, 1, 2});
  for (const auto& m : *enc_convs_) {
    x = torch::tanh(m->as<torch::nn::Conv2d>()->forward(x));
  }
  return torch::tanh(enc_dense_->forward(x.reshape({b, -1})));
}

ShapeNetImpl::Encoding ShapeNetImpl::EncodeMaps(const torch::Tensor& shape) {
  const int64_t b = shape.size(0);
  Encoding e;
  auto x = shape.reshape({b, kGrid, kGrid, kShapeChannels}).permute({0, 3, 1, 2});
  if (config_.grid_state()) {
    for (const auto& m : *state_enc_) x = torch::tanh(m->as<torch::nn::Conv2d>()->forward(x));
    e.latent = x.reshape({b, -1});  // the initial state map, flattened
    return e;
  }
  for (const auto& m : *enc_convs_) {
    x = torch::tanh(m->as<torch::nn::Conv2d>()->forward(x));
    if (x.size(2) > 1) e.maps.push_back(x);
  }
  e.latent = torch::tanh(enc_dense_->forward(x.reshape({b, -1})));
  return e;
}

torch::Tensor ShapeNetImpl::Latents(const torch::Tensor& latent0, const torch::Tensor& motions,
                                    const torch::Tensor& shape) {
  if (config_.grid_state()) {
    if (!shape.defined())
      throw std::logic_error("ShapeNet::Latents: the grid state needs the shape");
    return GridLatents(latent0, motions, shape);
  }
  const int64_t b = latent0.size(0);
  auto rep = latent0.unsqueeze(0).expand({config_.lstm_layers, b, config_.latent}).contiguous();
  auto zero = torch::zeros_like(rep);
  torch::Tensor h0 = config_.init_state == InitState::kCell ? zero : rep;
  torch::Tensor c0 = config_.init_state == InitState::kHidden ? zero : rep;
  auto input = RecurrentInput(config_, motions, motions.cumsum(1));
  auto out = lstm_->forward(input, std::make_tuple(h0, c0));
  return std::get<0>(out);
}

torch::Tensor ShapeNetImpl::Decode(const torch::Tensor& latents) {
  if (config_.vertex_decoder()) {
    throw std::logic_error("ShapeNet::Decode: the vertex decoder decodes through DecodeAt");
  }
  const int64_t n = latents.size(0);
  const int s = sizes_.back();
  auto x = torch::tanh(dec_dense_->forward(latents)).reshape({n, config_.channels.back(), s, s});
  const size_t layers = dec_convs_->size();
  for (size_t k = 0; k < layers; ++k) {
    x = (*dec_convs_)[k]->as<torch::nn::ConvTranspose2d>()->forward(x);
    if (k + 1 < layers) x = torch::tanh(x);  // linear output layer
  }
  // [N, 3, 32, 32] -> [N, 1024, 3]
  return x.permute({0, 2, 3, 1}).reshape({n, kVertices, 3});
}

namespace {

// Rotates the XY pairs starting at `channels` of the last dimension of t [B, ...] by the angle
// -theta (sign +1) or +theta (sign -1), heading [B, 2] = (cos theta, sin theta).
torch::Tensor RotateXY(const torch::Tensor& t, const torch::Tensor& heading,
                       std::initializer_list<int64_t> channels, double sign) {
  std::vector<int64_t> view(t.dim(), 1);
  view[0] = t.size(0);
  auto c = heading.select(1, 0).view(view);
  auto s = heading.select(1, 1).view(view) * sign;
  std::vector<torch::Tensor> parts;
  int64_t next = 0;
  for (int64_t k : channels) {
    if (k > next) parts.push_back(t.slice(-1, next, k));
    auto x = t.narrow(-1, k, 1), y = t.narrow(-1, k + 1, 1);
    parts.push_back(c * x + s * y);
    parts.push_back(c * y - s * x);
    next = k + 2;
  }
  if (next < t.size(-1)) parts.push_back(t.slice(-1, next));
  return torch::cat(parts, -1);
}

}  // namespace

ShapeNetImpl::Canonical ShapeNetImpl::ToCanonical(const torch::Tensor& shape,
                                                  const torch::Tensor& motions) const {
  if (!config_.canonical_heading) return {shape, motions, torch::Tensor()};
  // total XY displacement of both hands over the window; a window in which the hands (almost)
  // do not move keeps its orientation (cos 1, sin 0)
  auto total = motions.sum(1);                                   // [B, 6]
  auto dx = total.select(1, 0) + total.select(1, 3);
  auto dy = total.select(1, 1) + total.select(1, 4);
  auto len = (dx * dx + dy * dy).sqrt();
  const double eps = 1e-4;                                       // normalized units
  auto moving = len > eps;
  auto safe = len.clamp_min(eps);
  auto heading = torch::stack({torch::where(moving, dx / safe, torch::ones_like(dx)),
                               torch::where(moving, dy / safe, torch::zeros_like(dy))}, 1);
  return {RotateXY(shape, heading, {0}, 1.0), RotateXY(motions, heading, {0, 3}, 1.0), heading};
}

torch::Tensor ShapeNetImpl::FromCanonical(const torch::Tensor& shapes,
                                          const torch::Tensor& heading) const {
  if (!config_.canonical_heading) return shapes;
  return RotateXY(shapes, heading, {0}, -1.0);
}

torch::Tensor ShapeNetImpl::forward(const torch::Tensor& shape, const torch::Tensor& motions,
                                    const std::vector<int64_t>& frames) {
  Canonical in = ToCanonical(shape, motions);
  if (config_.vertex_decoder()) {
    Encoding enc = EncodeMaps(in.shape);
    auto latents = Latents(enc.latent, in.motions, in.shape);  // [B, T, L]
    const int64_t b = latents.size(0), t = latents.size(1);
    torch::Tensor idx = frames.empty() ? torch::arange(t, torch::kLong)
                                       : torch::tensor(frames, torch::kLong);
    idx = idx.unsqueeze(0).expand({b, idx.size(0)});
    return FromCanonical(DecodeAt(in.shape, enc, in.motions, latents, idx), in.heading);
  }
  auto latents = Latents(Encode(in.shape), in.motions);  // [B, T, L]
  if (!frames.empty()) {
    auto idx = torch::tensor(frames, torch::kLong);
    latents = latents.index_select(1, idx);
  }
  return FromCanonical(DecodeFrames(in.shape, latents), in.heading);
}

torch::Tensor ShapeNetImpl::DecodeFrames(const torch::Tensor& shape, const torch::Tensor& latents) {
  const int64_t b = latents.size(0), f = latents.size(1);
  auto shapes = Decode(latents.reshape({b * f, config_.latent})).reshape({b, f, kVertices, 3});
  if (config_.residual) shapes = shapes + shape.slice(2, 0, 3).unsqueeze(1);
  return shapes;
}

torch::Tensor ShapeNetImpl::DecodeAt(const torch::Tensor& shape, const Encoding& enc,
                                     const torch::Tensor& motions, const torch::Tensor& latents,
                                     const torch::Tensor& idx, const torch::Tensor& vertices) {
  const int64_t b = latents.size(0), f = idx.size(1), l = latents.size(2);
  auto chosen = latents.gather(1, idx.unsqueeze(2).expand({b, f, l}));  // [B, F, L]
  if (!config_.vertex_decoder()) {
    auto all = DecodeFrames(shape, chosen);
    return vertices.defined() ? all.index_select(2, vertices) : all;
  }
  // the hands' displacement after motion f: inclusive cumulative sum
  auto cumulative = motions.cumsum(1).gather(1, idx.unsqueeze(2).expand({b, f, kMotionInputs}));
  return DecodeVertex(shape, enc, chosen, cumulative, vertices);
}

namespace {

// Each hand's grasped vertex in `shape` [B, 1024, 5]: whether it holds one ([B, 2]) and that
// vertex's start position ([B, 2, 3], zero for a hand that holds nothing).
struct Grasps {
  torch::Tensor holds, xyz;
};
Grasps GraspsOf(const torch::Tensor& shape) {
  auto flags = shape.slice(2, 3, 5);
  return {flags.sum(1).clamp(0.0, 1.0),
          torch::einsum("bvh,bvk->bhk", {flags, shape.slice(2, 0, 3)})};
}

// Per frame, point and hand: hand(t) - point and its length, [B, F, K, 8] (hand 0's xyz,
// length, then hand 1's), zero offsets for a hand that holds nothing. hand(t) = the grasped
// vertex's start + `cumulative` [B, F, 6], the hands' summed motions; `points` [B, K, 3].
torch::Tensor HandOffsets(const Grasps& g, const torch::Tensor& cumulative,
                          const torch::Tensor& points) {
  const int64_t b = points.size(0), f = cumulative.size(1), k = points.size(1);
  auto hand = g.xyz.unsqueeze(1) + cumulative.reshape({b, f, 2, 3});  // [B, F, 2, 3]
  auto offset = (hand.unsqueeze(2) - points.unsqueeze(1).unsqueeze(3)) *
                g.holds.view({b, 1, 1, 2, 1});                // [B, F, K, 2, 3]
  auto length = (offset.pow(2).sum(-1, true) + 1e-6).sqrt();  // [B, F, K, 2, 1]
  return torch::cat({offset, length}, -1).reshape({b, f, k, 8});
}

}  // namespace

torch::Tensor ShapeNetImpl::GridLatents(const torch::Tensor& state0, const torch::Tensor& motions,
                                        const torch::Tensor& shape) {
  const int64_t b = shape.size(0), t = motions.size(1);
  const int cm = config_.map_channels, ms = config_.map_size;
  if (t == 0) return torch::zeros({b, 0, config_.StateSize()}, state0.options());
  // each cell's start position: the mean of its vertices
  auto grid_xyz = shape.slice(2, 0, 3).reshape({b, kGrid, kGrid, 3}).permute({0, 3, 1, 2});
  auto cells = torch::adaptive_avg_pool2d(grid_xyz, {ms, ms}).flatten(2).transpose(1, 2);
  auto cumulative = motions.cumsum(1);  // inclusive: where the hands are after motion f
  auto input = RecurrentInput(config_, motions, cumulative);
  // the input half of every frame's gates at once: [B, T, 4C, ms, ms]
  auto x = cell_hands_->forward(HandOffsets(GraspsOf(shape), cumulative, cells)) +
           cell_motion_->forward(input).unsqueeze(2);  // [B, T, P, 4C]
  // one tensor per frame at once: select(1, f) in the loop would make each frame's backward
  // write a zero tensor the size of x
  auto frames = x.transpose(2, 3).reshape({b, t, 4 * cm, ms, ms}).unbind(1);
  auto state = state0.reshape({b, cm, ms, ms});
  torch::Tensor h = config_.init_state == InitState::kCell ? torch::zeros_like(state) : state;
  torch::Tensor c = config_.init_state == InitState::kHidden ? torch::zeros_like(state) : state;
  if (!torch::GradMode::is_enabled()) return GridRecurrenceNoGrad(frames, h, c);
  std::vector<torch::Tensor> out;
  out.reserve(t);
  for (int64_t f = 0; f < t; ++f) {
    auto gates = (frames[f] + cell_recurrent_->forward(h)).chunk(4, 1);
    c = torch::sigmoid(gates[1]) * c + torch::sigmoid(gates[0]) * torch::tanh(gates[2]);
    h = torch::sigmoid(gates[3]) * torch::tanh(c);
    out.push_back(h.reshape({b, -1}));
  }
  return torch::stack(out, 1);
}

namespace {

// One frame's LSTM update for one example, in place: `gates` holds the input, forget, cell and
// output gates' pre-activations one after another, n values each.
template <typename T>
void UpdateCell(const T* gates, int64_t n, T* c, T* h) {
  using Array = Eigen::Array<T, Eigen::Dynamic, 1>;
  using ConstMap = Eigen::Map<const Array>;
  Eigen::Map<Array> cell(c, n), hidden(h, n);
  ConstMap in(gates, n), forget(gates + n, n), candidate(gates + 2 * n, n), out(gates + 3 * n, n);
  cell = forget.logistic() * cell + in.logistic() * candidate.tanh();
  hidden = out.logistic() * cell.tanh();
}

}  // namespace

torch::Tensor ShapeNetImpl::GridRecurrenceNoGrad(const std::vector<torch::Tensor>& frames,
                                                 torch::Tensor h, torch::Tensor c) {
  // the same numbers as the autograd loop; one fused pass per frame instead of ten elementwise
  // tensors (100 frames of the 32-channel state at batch 1: docs/predictor.md, "Measured speed")
  h = h.contiguous().clone();
  c = c.contiguous().clone();
  const int64_t b = h.size(0), n = h[0].numel(), t = static_cast<int64_t>(frames.size());
  auto out = torch::empty({b, t, n}, h.options());
  AT_DISPATCH_FLOATING_TYPES(h.scalar_type(), "GridRecurrenceNoGrad", [&] {
    for (int64_t f = 0; f < t; ++f) {
      auto gates = cell_recurrent_->forward(h);
      gates.add_(frames[f]);
      gates = gates.contiguous();
      for (int64_t e = 0; e < b; ++e) {
        scalar_t* he = h.data_ptr<scalar_t>() + e * n;
        UpdateCell(gates.data_ptr<scalar_t>() + e * 4 * n, n, c.data_ptr<scalar_t>() + e * n, he);
        std::copy(he, he + n, out.data_ptr<scalar_t>() + (e * t + f) * n);
      }
    }
  });
  return out;
}

torch::Tensor ShapeNetImpl::DecodeVertex(const torch::Tensor& shape, const Encoding& enc,
                                         const torch::Tensor& latents,
                                         const torch::Tensor& cumulative,
                                         const torch::Tensor& vertices) {
  const int64_t b = latents.size(0), f = latents.size(1);
  const bool some = vertices.defined();
  const int64_t k = some ? vertices.size(0) : kVertices;
  const int h = config_.vertex_hidden, cm = config_.map_channels, ms = config_.map_size;
  auto xyz = shape.slice(2, 0, 3);                           // [B, 1024, 3]
  auto flags = shape.slice(2, 3, 5);                         // [B, 1024, 2]
  auto uv = uv_.to(shape.scalar_type()).unsqueeze(0).expand({b, kVertices, 2});
  const Grasps grasps = GraspsOf(shape);
  auto grasp_uv = torch::einsum("bvh,bvk->bhk", {flags, uv});  // [B, 2, 2]
  auto duv = uv.unsqueeze(2) - grasp_uv.unsqueeze(1);          // [B, 1024, 2, 2]
  auto grid_dist =
      duv.pow(2).sum(-1).clamp_min(1e-12).sqrt() * grasps.holds.unsqueeze(1);  // [B, 1024, 2]
  std::vector<torch::Tensor> statics{xyz, flags, uv, grid_dist,
                                     grasps.holds.unsqueeze(1).expand({b, kVertices, 2})};
  if (config_.skip) {
    for (const auto& m : enc.maps) {
      auto up = UpsampleToGrid(m);
      statics.push_back(up.permute({0, 2, 3, 1}).reshape({b, kVertices, m.size(1)}));
    }
  }
  auto statics_in = torch::cat(statics, 2);                          // [B, 1024, S]
  if (some) {
    statics_in = statics_in.index_select(1, vertices);                   // [B, K, S]
    xyz = xyz.index_select(1, vertices);
  }
  auto pre_static = vertex_static_->forward(statics_in);                 // [B, K, H]
  // per frame and hand: hand(t) - s_i,v and its length (zero for a hand that holds nothing)
  auto pre_dynamic = vertex_dynamic_->forward(HandOffsets(grasps, cumulative, xyz));  // [B,F,K,H]
  // the coarse map (the grid state itself, or the LSTM's latent mapped onto it), upsampled
  auto z = latents.reshape({b * f, config_.StateSize()});
  auto map = config_.grid_state()
                 ? z.reshape({b * f, cm, ms, ms})
                 : torch::tanh(map_dense_->forward(z)).reshape({b * f, cm, ms, ms});
  map = map_proj_->forward(torch::tanh(map_conv_->forward(map)));  // [BF, H, ms, ms]
  map = UpsampleToGrid(map).reshape({b * f, h, kVertices});
  if (some) map = map.index_select(2, vertices);
  auto pre_map = map.permute({0, 2, 1}).reshape({b, f, k, h});
  auto x = torch::tanh(pre_static.unsqueeze(1) + pre_dynamic + pre_map);
  for (const auto& m : *vertex_hidden_) x = torch::tanh(m->as<torch::nn::Linear>()->forward(x));
  return xyz.unsqueeze(1) + vertex_out_->forward(x);
}

int64_t ShapeNetImpl::ParameterCount() const {
  int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

}  // namespace refold::predict
