#include "predict/predictor.h"

#include <cmath>
#include <cstring>
#include <sstream>

#include "core/error.h"
#include "manip/manipulation.h"

namespace refold::predict {
namespace {

// The fewest parameters a net of `c` has (its LSTM's hidden-to-hidden weights, its encoder's
// and decoder's dense layers and convolutions): with 2 bytes a parameter at least, a config
// that needs more than model.pt holds is refused before the net is built.
double MinParameterCount(const PredictorConfig& c) {
  if (c.grid_state()) {  // the 3x3 recurrence and the per-vertex layers
    return 36.0 * c.map_channels * c.map_channels +
           static_cast<double>(c.vertex_hidden) * c.vertex_hidden * (c.vertex_layers - 1);
  }
  const double latent = c.latent;
  double n = 4.0 * latent * latent * c.lstm_layers;
  const int side = c.EncoderSizes().back();
  n += static_cast<double>(c.channels.back()) * side * side * latent;  // encoder dense
  for (size_t l = 1; l < c.channels.size(); ++l) {
    n += static_cast<double>(c.channels[l - 1]) * c.channels[l] * c.kernels[l] * c.kernels[l];
  }
  if (c.vertex_decoder()) {
    n += latent * c.map_channels * c.map_size * c.map_size;
    n += static_cast<double>(c.vertex_hidden) * c.vertex_hidden * c.vertex_layers;
  }
  return n;
}

}  // namespace

Points TensorToPoints(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kFloat32).contiguous();
  Points p(kVertices, 3);
  std::memcpy(p.data(), c.data_ptr<float>(), sizeof(float) * kVertices * 3);
  return p;
}

torch::Tensor PointsToTensor(const Points& p, torch::Dtype dtype) {
  auto t = torch::from_blob(const_cast<float*>(p.data()), {p.rows(), 3}, torch::kFloat32);
  return t.clone().to(dtype);
}

torch::Tensor ShapeInput(const Points& normalized_mesh, const std::array<int, 2>& grasped,
                         torch::Dtype dtype) {
  CheckGridMesh(normalized_mesh, "input mesh");
  auto t = torch::zeros({1, kVertices, kShapeChannels}, torch::kFloat64);
  auto a = t.accessor<double, 3>();
  for (int v = 0; v < kVertices; ++v) {
    for (int k = 0; k < 3; ++k) a[0][v][k] = normalized_mesh(v, k);
  }
  for (int h = 0; h < 2; ++h) {
    if (grasped[h] < -1 || grasped[h] >= kVertices) {
      throw InputError("grasp of hand " + std::to_string(h) + ": vertex " +
                       std::to_string(grasped[h]) + " is not on the 32x32 cloth");
    }
    if (grasped[h] >= 0) a[0][grasped[h]][3 + h] = 1.0;
  }
  return t.to(dtype);
}

torch::Tensor MotionInput(const HandMotions& motions, int settle_frames, torch::Dtype dtype) {
  if (settle_frames < 0) throw std::invalid_argument("settle_frames must be >= 0");
  const int64_t t = static_cast<int64_t>(motions.size()) + settle_frames;
  if (t > manip::kMaxMotionFrames + manip::kMaxSettleFrames) {
    throw InputError("motions: " + std::to_string(motions.size()) + " frames and " +
                     std::to_string(settle_frames) + " settle frames are more than the " +
                     std::to_string(manip::kMaxMotionFrames + manip::kMaxSettleFrames) +
                     " a prediction may have");
  }
  auto m = torch::zeros({1, t, kMotionInputs}, torch::kFloat64);
  auto a = m.accessor<double, 3>();
  for (size_t f = 0; f < motions.size(); ++f) {
    for (int h = 0; h < 2; ++h) {
      for (int k = 0; k < 3; ++k) {
        double x = motions[f][h][k];
        if (!std::isfinite(x)) {
          throw InputError("motions: frame " + std::to_string(f) + " hand " + std::to_string(h) +
                           " is not finite");
        }
        a[0][f][3 * h + k] = x;
      }
    }
  }
  return m.to(dtype);
}

void CheckShapeTensor(const torch::Tensor& shape, const std::string& what) {
  if (shape.dim() != 3 || shape.size(1) != kVertices || shape.size(2) != kShapeChannels) {
    std::ostringstream s;
    s << what << ": expected [B, 1024, 5], got " << shape.sizes();
    throw InputError(s.str());
  }
  if (!torch::isfinite(shape).all().item<bool>()) throw InputError(what + ": not finite (NaN)");
}

void CheckMotionTensor(const torch::Tensor& motions, const std::string& what) {
  if (motions.dim() != 3 || motions.size(2) != kMotionInputs || motions.size(1) < 1) {
    std::ostringstream s;
    s << what << ": expected [B, T, 6] with T >= 1 (hand 0 xyz, hand 1 xyz per frame), got "
      << motions.sizes();
    throw InputError(s.str());
  }
  if (!torch::isfinite(motions.detach()).all().item<bool>()) {
    throw InputError(what + ": not finite (NaN or infinite motion)");
  }
}

Predictor::Predictor(const PredictorConfig& config) : net_(config) {
  info_.kind = "predictor";
  info_.config = config.ToJson();
}

Predictor Predictor::Load(const std::string& dir) {
  nn::ModelInfo info = nn::ReadModelInfo(dir, "predictor");
  PredictorConfig config;
  try {
    config = PredictorConfig::FromJson(info.config);
  } catch (const InputError& e) {
    throw InputError(dir + "/model.json: " + e.what());
  }
  // float16 is the smallest storage: a config that asks for more is refused before it is built
  nn::CheckWeightsFit(dir, MinParameterCount(config), 2, true);
  Predictor p(config);
  nn::LoadWeights(dir, *p.net_);
  p.net_->eval();
  p.info_ = info;
  return p;
}

void Predictor::Save(const std::string& dir, nn::ModelInfo info) const {
  info.kind = "predictor";
  info.config = config().ToJson();
  nn::SaveModel(dir, *net_, info);
}

void Predictor::To(torch::Dtype dtype) { net_->to(dtype); }

torch::Dtype Predictor::dtype() const {
  return net_->parameters().front().scalar_type();
}

torch::Tensor Predictor::Prepare(const torch::Tensor& shape, int64_t batch) const {
  CheckShapeTensor(shape);
  if (shape.size(0) != batch && shape.size(0) != 1) {
    throw InputError("shape batch " + std::to_string(shape.size(0)) + " differs from the " +
                     std::to_string(batch) + " motion sequences");
  }
  auto s = shape.to(dtype());
  return shape.size(0) == batch ? s : s.expand({batch, kVertices, kShapeChannels});
}

torch::Tensor Predictor::Rollout(const torch::Tensor& shape, const torch::Tensor& motions,
                                 const std::vector<int64_t>& frames) const {
  CheckMotionTensor(motions);
  const int64_t t = motions.size(1);
  for (int64_t f : frames) {
    if (f < 0 || f >= t) {
      throw InputError("frame " + std::to_string(f) + " is outside the " + std::to_string(t) +
                       " predicted frames");
    }
  }
  auto s = Prepare(shape, motions.size(0));
  if (motions.requires_grad()) return net_->forward(s, motions, frames);
  torch::NoGradGuard no_grad;
  return net_->forward(s, motions.to(dtype()), frames);
}

torch::Tensor Predictor::Final(const torch::Tensor& shape, const torch::Tensor& motions) const {
  CheckMotionTensor(motions);
  return Rollout(shape, motions, {motions.size(1) - 1}).select(1, 0);
}

OutcomeGradient Predictor::FinalGradient(const torch::Tensor& shape, const torch::Tensor& motions,
                                         const OutcomeLoss& loss) const {
  CheckMotionTensor(motions);
  auto m = motions.detach().to(dtype()).clone().set_requires_grad(true);
  auto s = Prepare(shape, m.size(0));
  // the net's parameters need no gradient here: switch them off for this pass
  std::vector<torch::Tensor> params = net_->parameters();
  std::vector<bool> was;
  for (auto& p : params) {
    was.push_back(p.requires_grad());
    p.set_requires_grad(false);
  }
  OutcomeGradient g;
  try {
    auto out = net_->forward(s, m, {m.size(1) - 1}).select(1, 0);
    auto l = loss(out, m);
    if (l.dim() != 1 || l.size(0) != m.size(0)) {
      throw std::invalid_argument("OutcomeLoss must return one value per candidate");
    }
    g.grad = torch::autograd::grad({l.sum()}, {m})[0];
    g.loss = l.detach();
    g.outcome = out.detach();
  } catch (...) {
    for (size_t i = 0; i < params.size(); ++i) params[i].set_requires_grad(was[i]);
    throw;
  }
  for (size_t i = 0; i < params.size(); ++i) params[i].set_requires_grad(was[i]);
  return g;
}

Predictor::WorldInputs Predictor::PrepareWorld(const Points& mesh, const std::array<int, 2>& grasped,
                                               const HandMotions& world_motions,
                                               int settle_frames) const {
  CheckGridMesh(mesh, "input mesh");
  for (size_t f = 0; f < world_motions.size(); ++f) {
    for (int h = 0; h < 2; ++h) {
      if (grasped[h] < 0 && world_motions[f][h].norm() > 0) {
        throw InputError("motions: frame " + std::to_string(f) + " moves hand " +
                         std::to_string(h) + ", which holds nothing");
      }
    }
  }
  if (world_motions.empty() && settle_frames == 0) throw InputError("motions: no frames");
  WorldInputs in;
  in.frame = ManipulationFrame(mesh);
  HandMotions nm(world_motions.size());
  for (size_t f = 0; f < world_motions.size(); ++f) {
    for (int h = 0; h < 2; ++h) nm[f][h] = NormFrame::VectorToNormalized(world_motions[f][h]);
  }
  in.shape = ShapeInput(in.frame.ToNormalized(mesh), grasped, dtype());
  in.motions = MotionInput(nm, settle_frames, dtype());
  return in;
}

std::vector<Points> Predictor::PredictWorld(const Points& mesh, const std::array<int, 2>& grasped,
                                            const HandMotions& world_motions, int settle_frames,
                                            bool all_frames) const {
  const WorldInputs in = PrepareWorld(mesh, grasped, world_motions, settle_frames);
  const int64_t t = in.motions.size(1);
  std::vector<int64_t> frames;
  if (!all_frames) frames.push_back(t - 1);
  const torch::Tensor out = Rollout(in.shape, in.motions, frames).select(0, 0);
  std::vector<Points> result;
  for (int64_t f = 0; f < out.size(0); ++f) result.push_back(in.frame.ToWorld(TensorToPoints(out[f])));
  return result;
}

Predictor::WorldGradient Predictor::GradientWorld(const Points& mesh,
                                                  const std::array<int, 2>& grasped,
                                                  const HandMotions& world_motions,
                                                  int settle_frames, const Points& goal) const {
  CheckGridMesh(goal, "goal mesh");
  const WorldInputs in = PrepareWorld(mesh, grasped, world_motions, settle_frames);
  const torch::Tensor goal_t = PointsToTensor(in.frame.ToNormalized(goal), dtype()).unsqueeze(0);
  const OutcomeGradient g = FinalGradient(in.shape, in.motions,
                                          [&](const torch::Tensor& outcome, const torch::Tensor&) {
                                            return (outcome - goal_t).pow(2).mean({1, 2});
                                          });
  WorldGradient r;
  r.loss = g.loss.item<double>();
  r.outcome = in.frame.ToWorld(TensorToPoints(g.outcome.select(0, 0)));
  // normalized = world * kNormScale, so d loss / d world = d loss / d normalized * kNormScale
  const torch::Tensor grad = g.grad.select(0, 0).to(torch::kFloat64).contiguous();
  auto a = grad.accessor<double, 2>();
  r.grad.resize(world_motions.size());
  for (size_t f = 0; f < world_motions.size(); ++f) {
    for (int h = 0; h < 2; ++h) {
      for (int k = 0; k < 3; ++k) r.grad[f][h][k] = a[f][3 * h + k] * kNormScale;
    }
  }
  return r;
}

}  // namespace refold::predict
