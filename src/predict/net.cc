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

torch::Tensor ShapeNetImpl::forward(const torch::Tensor& shape, const torch::Tensor& motions,
                                    const std::vector<int64_t>& frames) {
  auto latents = Latents(Encode(shape), motions);  // [B, T, L]
  if (!frames.empty()) {
    auto idx = torch::tensor(frames, torch::kLong);
    latents = latents.index_select(1, idx);
  }
  return DecodeFrames(shape, latents);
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
