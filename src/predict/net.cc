#include "predict/net.h"

#include "core/grid.h"

namespace refold::predict {

ShapeNetImpl::ShapeNetImpl(const PredictorConfig& config) : config_(config) {
  config_.Validate();
  sizes_ = config_.EncoderSizes();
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
      "lstm", torch::nn::LSTM(torch::nn::LSTMOptions(kMotionInputs * (config_.cumulative_input ? 2 : 1),
                                                     config_.latent)
                                  .num_layers(config_.lstm_layers)
                                  .batch_first(true)));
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
  const int64_t b = shape.size(0);
  // [B, 1024, 5] -> [B, 5, 32, 32] (channel, i, j)
  auto x = shape.reshape({b, kGrid, kGrid, kShapeChannels}).permute({0, 3, 1, 2});
  for (const auto& m : *enc_convs_) {
    x = torch::tanh(m->as<torch::nn::Conv2d>()->forward(x));
  }
  return torch::tanh(enc_dense_->forward(x.reshape({b, -1})));
}

torch::Tensor ShapeNetImpl::Latents(const torch::Tensor& latent0, const torch::Tensor& motions) {
  const int64_t b = latent0.size(0);
  auto rep = latent0.unsqueeze(0).expand({config_.lstm_layers, b, config_.latent}).contiguous();
  auto zero = torch::zeros_like(rep);
  torch::Tensor h0 = config_.init_state == InitState::kCell ? zero : rep;
  torch::Tensor c0 = config_.init_state == InitState::kHidden ? zero : rep;
  auto input = motions * config_.motion_scale;
  if (config_.cumulative_input) input = torch::cat({input, motions.cumsum(1)}, 2);
  auto out = lstm_->forward(input, std::make_tuple(h0, c0));
  return std::get<0>(out);
}

torch::Tensor ShapeNetImpl::Decode(const torch::Tensor& latents) {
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

int64_t ShapeNetImpl::ParameterCount() const {
  int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

}  // namespace refold::predict
