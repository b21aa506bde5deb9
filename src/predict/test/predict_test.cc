#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/normalize.h"
#include "core/test/expect_throws_message.h"
#include "nn/checkpoint.h"
#include "predict/evaluate.h"
#include "predict/examples.h"
#include "predict/net.h"
#include "predict/predictor.h"
#include "predict/train.h"

namespace refold::predict {
namespace {
namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("refold_predict_test_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

torch::Tensor RandomShape(int64_t b, torch::Dtype dtype = torch::kFloat32) {
  auto s = torch::randn({b, kVertices, kShapeChannels}, torch::dtype(dtype)) * 0.5;
  s.slice(2, 3, 5).zero_();
  s.select(2, 3).select(1, 0).fill_(1.0);
  return s;
}

TEST(PredictorConfig, PaperEncoderSizesAreThePapers) {
  auto c = PredictorConfig::Paper();
  EXPECT_EQ(c.EncoderSizes(), (std::vector<int>{32, 15, 5, 1}));
  EXPECT_EQ(c.lstm_layers, 10);
  EXPECT_EQ(c.latent, 256);
  auto back = PredictorConfig::FromJson(c.ToJson());
  EXPECT_EQ(back.channels, c.channels);
  EXPECT_EQ(back.init_state, c.init_state);
  PredictorConfig bad = c;
  bad.strides = {2, 3};
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "PredictorConfig.channels, kernels and strides must have the same length");
  bad = c;
  bad.kernels = {3, 3, 9};
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "PredictorConfig.kernels[2] = 9 exceeds the input size");
  EXPECT_THROWS_MESSAGE(PredictorConfig::Preset("huge"), std::invalid_argument,
                        "preset must be paper, compact, vertex or grid, got 'huge'");
}

TEST(ShapeNet, OutputShapesForBothPresets) {
  torch::NoGradGuard ng;
  for (const auto& c : {PredictorConfig::Paper(), PredictorConfig::Compact()}) {
    ShapeNet net(c);
    auto shape = RandomShape(2);
    auto m = torch::randn({2, 4, 6}) * 0.01;
    EXPECT_EQ(net->Encode(shape).sizes(), (std::vector<int64_t>{2, c.latent})) << c.preset;
    EXPECT_EQ(net->forward(shape, m).sizes(), (std::vector<int64_t>{2, 4, 1024, 3})) << c.preset;
    EXPECT_EQ(net->forward(shape, m, {3}).sizes(), (std::vector<int64_t>{2, 1, 1024, 3}));
    EXPECT_EQ(net->Decode(torch::randn({5, c.latent})).sizes(),
              (std::vector<int64_t>{5, 1024, 3}));
    // the requested frames are the same as the corresponding full-rollout frames
    auto all = net->forward(shape, m);
    auto some = net->forward(shape, m, {1, 3});
    EXPECT_TRUE(torch::allclose(some.select(1, 1), all.select(1, 3), 1e-5, 1e-6));
    EXPECT_TRUE(torch::allclose(some.select(1, 0), all.select(1, 1), 1e-5, 1e-6));
  }
}

TEST(ShapeNet, ResidualOutputIsTheInputShapePlusTheDecodersChange) {
  EXPECT_FALSE(PredictorConfig::Paper().residual);  // the paper decodes shapes directly
  PredictorConfig c = PredictorConfig::Tiny();
  c.residual = true;
  torch::manual_seed(5);
  ShapeNet net(c);
  auto shape = RandomShape(2);
  auto motions = torch::randn({2, 4, kMotionInputs}) * 0.01;
  torch::NoGradGuard ng;
  auto with_change = net->forward(shape, motions);
  for (auto& p : net->named_parameters()) {
    if (p.key().rfind("dec_convs.2.", 0) == 0) p.value().zero_();  // the output layer
  }
  auto unchanged = net->forward(shape, motions);   // [2, 4, 1024, 3]
  auto input = shape.slice(2, 0, 3).unsqueeze(1).expand_as(unchanged);
  EXPECT_LT((unchanged - input).abs().max().item<double>(), 1e-6);
  EXPECT_GT((with_change - input).abs().max().item<double>(), 1e-4);
  // and the flag round-trips through model.json
  EXPECT_TRUE(PredictorConfig::FromJson(c.ToJson()).residual);
}

// Rotates xyz triples (channels k, k+1 are x, y) of the last dimension by angle a about z.
torch::Tensor Turn(const torch::Tensor& t, double a, std::vector<int64_t> xs) {
  auto r = t.clone();
  for (int64_t k : xs) {
    auto x = t.select(-1, k), y = t.select(-1, k + 1);
    r.select(-1, k).copy_(std::cos(a) * x - std::sin(a) * y);
    r.select(-1, k + 1).copy_(std::sin(a) * x + std::cos(a) * y);
  }
  return r;
}

// The vertex decoder at test sizes (skip connections on).
PredictorConfig TinyVertex() {
  PredictorConfig c = PredictorConfig::Tiny();
  c.decoder = "vertex";
  c.vertex_hidden = 8;
  c.map_channels = 4;
  c.map_size = 4;
  return c;
}

// The same with the cumulative input and the canonical heading.
PredictorConfig CanonicalTinyVertex() {
  PredictorConfig c = TinyVertex();
  c.canonical_heading = true;
  c.cumulative_input = true;
  return c;
}

// `c` with the convolutional LSTM on the grid in place of the LSTM.
PredictorConfig WithGridState(PredictorConfig c) {
  c.recurrent = "conv";
  c.skip = false;
  return c;
}

// The vertex decoder with the convolutional LSTM on the grid, at test sizes.
PredictorConfig TinyGrid() { return WithGridState(TinyVertex()); }

enum class TinyNet { kTransposed, kVertex, kGrid };
PredictorConfig Tiny(TinyNet n) {
  if (n == TinyNet::kVertex) return TinyVertex();
  if (n == TinyNet::kGrid) return TinyGrid();
  return PredictorConfig::Tiny();
}

// (cumulative input, canonical heading, net)
class GradientCheck : public ::testing::TestWithParam<std::tuple<bool, bool, TinyNet>> {};

// plain, with the cumulative-displacement input (its gradient runs through cumsum) and with the
// canonical heading (through the heading's dependence on the motions)
TEST_P(GradientCheck, GradientWrtMotionsMatchesFiniteDifferences) {
  torch::manual_seed(5);
  PredictorConfig config = Tiny(std::get<2>(GetParam()));
  config.cumulative_input = std::get<0>(GetParam());
  config.canonical_heading = std::get<1>(GetParam());
  EXPECT_EQ(PredictorConfig::FromJson(config.ToJson()).cumulative_input, config.cumulative_input);
  EXPECT_EQ(PredictorConfig::FromJson(config.ToJson()).canonical_heading,
            config.canonical_heading);
  Predictor p(config);
  p.To(torch::kFloat64);
  auto shape = RandomShape(1, torch::kFloat64);
  shape[0][700][4] = 1.0;  // hand 1 holds a vertex too
  auto m = torch::randn({2, 6, 6}, torch::kFloat64) * 0.02;
  auto goal = torch::randn({1, 1024, 3}, torch::kFloat64) * 0.3;
  OutcomeLoss loss = [&](const torch::Tensor& o, const torch::Tensor& mo) {
    return (o - goal).pow(2).mean({1, 2}) + 0.1 * mo.pow(2).sum({1, 2});
  };
  OutcomeGradient g = p.FinalGradient(shape, m, loss);
  ASSERT_EQ(g.grad.sizes(), m.sizes());
  const double eps = 1e-6;
  double max_rel = 0;
  for (int b = 0; b < 2; ++b) {
    for (int t : {0, 3, 5}) {
      for (int k = 0; k < 6; ++k) {
        auto mp = m.clone(), mm = m.clone();
        mp[b][t][k] += eps;
        mm[b][t][k] -= eps;
        double lp = loss(p.Final(shape, mp), mp)[b].item<double>();
        double lm = loss(p.Final(shape, mm), mm)[b].item<double>();
        double fd = (lp - lm) / (2 * eps);
        double an = g.grad[b][t][k].item<double>();
        max_rel = std::max(max_rel, std::abs(fd - an) / std::max(1e-6, std::abs(fd) + std::abs(an)));
      }
    }
  }
  EXPECT_LT(max_rel, 1e-5);
  // the net's parameters are left as they were (trainable, no gradient accumulated)
  for (const auto& q : p.net()->parameters()) {
    EXPECT_TRUE(q.requires_grad());
    EXPECT_FALSE(q.grad().defined());
  }
  // gradient of candidate b depends only on candidate b
  OutcomeGradient g0 = p.FinalGradient(shape, m.slice(0, 0, 1), loss);
  EXPECT_TRUE(torch::allclose(g0.grad[0], g.grad[0], 1e-10, 1e-12));
}
INSTANTIATE_TEST_SUITE_P(Predictor, GradientCheck,
                         ::testing::Values(std::make_tuple(false, false, TinyNet::kTransposed),
                                           std::make_tuple(true, false, TinyNet::kTransposed),
                                           std::make_tuple(false, true, TinyNet::kTransposed),
                                           std::make_tuple(false, false, TinyNet::kVertex),
                                           std::make_tuple(true, true, TinyNet::kVertex),
                                           std::make_tuple(false, false, TinyNet::kGrid),
                                           std::make_tuple(true, true, TinyNet::kGrid)));

TEST(VertexDecoder, UpsamplingIsTorchsBilinearWithAlignedCorners) {
  torch::manual_seed(2);
  for (int n : {1, 5, 8, 15}) {
    auto maps = torch::randn({3, 4, n, n}, torch::kFloat64);
    auto want = torch::nn::functional::interpolate(
        maps, torch::nn::functional::InterpolateFuncOptions()
                  .size(std::vector<int64_t>{32, 32})
                  .mode(torch::kBilinear)
                  .align_corners(true));
    EXPECT_LT((UpsampleToGrid(maps) - want).abs().max().item<double>(), 1e-12) << n;
  }
  EXPECT_THROWS_MESSAGE(UpsampleToGrid(torch::zeros({2, 3, 4, 5})), std::invalid_argument,
                        "UpsampleToGrid: expected [..., n, n]");
}

TEST(VertexDecoder, ShapesFramesAndConfigRoundTrip) {
  auto c = PredictorConfig::Vertex();
  EXPECT_EQ(c.decoder, "vertex");
  EXPECT_TRUE(c.cumulative_input && c.canonical_heading && c.skip);
  auto back = PredictorConfig::FromJson(c.ToJson());
  EXPECT_EQ(back.decoder, "vertex");
  EXPECT_EQ(back.vertex_hidden, c.vertex_hidden);
  EXPECT_EQ(back.map_size, c.map_size);
  EXPECT_EQ(back.vertex_layers, c.vertex_layers);
  // models written without the field are transposed-decoder models
  auto old = PredictorConfig::Compact().ToJson();
  old.erase("decoder");
  EXPECT_EQ(PredictorConfig::FromJson(old).decoder, "transposed");
  PredictorConfig bad = c;
  bad.decoder = "mlp";
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "PredictorConfig.decoder must be transposed or vertex, got 'mlp'");
  bad = c;
  bad.residual = true;
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "PredictorConfig.residual: the vertex decoder always outputs");
  auto j = c.ToJson();
  j["map_size"] = 0;
  EXPECT_THROWS_MESSAGE(PredictorConfig::FromJson(j), InputError,
                        "map_size must be a whole number in [1, 32]");
  torch::manual_seed(3);
  ShapeNet net(c);
  EXPECT_LT(net->ParameterCount() * 2, 3'000'000);  // <= 3 MB even as float16... and float32:
  EXPECT_LT(net->ParameterCount() * 4, 3'000'000);
  torch::NoGradGuard ng;
  auto shape = RandomShape(2);
  auto m = torch::randn({2, 5, 6}) * 0.01;
  auto all = net->forward(shape, m);
  EXPECT_EQ(all.sizes(), (std::vector<int64_t>{2, 5, 1024, 3}));
  auto some = net->forward(shape, m, {4, 1});
  EXPECT_TRUE(torch::allclose(some.select(1, 0), all.select(1, 4), 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(some.select(1, 1), all.select(1, 1), 1e-5, 1e-6));
  EXPECT_THROWS_MESSAGE(net->Decode(torch::randn({1, c.latent})), std::logic_error,
                        "the vertex decoder decodes through DecodeAt");
}

TEST(VertexDecoder, OutputIsTheStartShapePlusAPerVertexChange) {
  torch::manual_seed(4);
  ShapeNet net(TinyVertex());
  auto shape = RandomShape(2);
  auto m = torch::randn({2, 4, 6}) * 0.05;
  torch::NoGradGuard ng;
  auto with_change = net->forward(shape, m);
  auto input = shape.slice(2, 0, 3).unsqueeze(1).expand_as(with_change);
  // the output layer starts small: near "nothing moves", not at it
  EXPECT_GT((with_change - input).abs().max().item<double>(), 1e-5);
  EXPECT_LT((with_change - input).abs().max().item<double>(), 0.5);
  for (auto& p : net->named_parameters()) {
    if (p.key().rfind("vertex_out.", 0) == 0) p.value().zero_();
  }
  EXPECT_LT((net->forward(shape, m) - input).abs().max().item<double>(), 1e-6);
}

// The hand offsets hand(t) - s_i,v give the motions a path to the output that does not pass
// through the LSTM: with the latent's map cut off, the gradient w.r.t. the motions is still
// there, and it vanishes only when the offsets' weights are cut too.
TEST(VertexDecoder, HandOffsetsGiveTheMotionsADirectPath) {
  torch::manual_seed(6);
  auto c = TinyVertex();
  Predictor p(c);  // no canonical heading: the motions reach the output only through the net
  p.To(torch::kFloat64);
  auto shape = RandomShape(1, torch::kFloat64);  // hand 0 holds vertex 0
  auto m = torch::randn({1, 4, 6}, torch::kFloat64) * 0.03;
  m.slice(2, 3, 6).zero_();  // hand 1 holds nothing
  OutcomeLoss loss = [&](const torch::Tensor& o, const torch::Tensor&) {
    return o.pow(2).mean({1, 2});
  };
  auto cut = [&](const std::string& prefix) {
    torch::NoGradGuard ng;
    for (auto& q : p.net()->named_parameters()) {
      if (q.key().rfind(prefix, 0) == 0) q.value().zero_();
    }
  };
  EXPECT_GT(p.FinalGradient(shape, m, loss).grad.abs().sum().item<double>(), 0);
  cut("map_proj.");
  auto direct = p.FinalGradient(shape, m, loss).grad;
  EXPECT_GT(direct.slice(2, 0, 3).abs().sum().item<double>(), 1e-6);  // hand 0's motions
  EXPECT_EQ(direct.slice(2, 3, 6).abs().sum().item<double>(), 0.0);   // hand 1 holds nothing
  cut("vertex_dynamic.");
  EXPECT_EQ(p.FinalGradient(shape, m, loss).grad.abs().sum().item<double>(), 0.0);
}

// The training loss's vertex subset decodes only those vertices: the same numbers as the
// full decode's columns, skip connections and canonical heading included.
TEST(VertexDecoder, DecodingSomeVerticesGivesTheFullDecodesColumns) {
  for (bool grid : {false, true}) {
    torch::manual_seed(8);
    PredictorConfig c = CanonicalTinyVertex();
    if (grid) c = WithGridState(c);
    ShapeNet net(c);
    auto shape = RandomShape(2);
    auto m = torch::randn({2, 5, 6}) * 0.03;
    torch::NoGradGuard ng;
    auto in = net->ToCanonical(shape, m);
    auto enc = net->EncodeMaps(in.shape);
    auto latents = net->Latents(enc.latent, in.motions, in.shape);
    auto idx = torch::tensor(std::vector<int64_t>{4, 0, 2, 4, 1, 3}, torch::kLong).view({2, 3});
    auto vertices = torch::tensor(std::vector<int64_t>{1023, 0, 517, 33, 32, 600}, torch::kLong);
    auto full = net->DecodeAt(in.shape, enc, in.motions, latents, idx);
    auto some = net->DecodeAt(in.shape, enc, in.motions, latents, idx, vertices);
    ASSERT_EQ(some.sizes(), (std::vector<int64_t>{2, 3, 6, 3}));
    EXPECT_LT((some - full.index_select(2, vertices)).abs().max().item<double>(), 1e-6) << grid;
  }
}

TEST(VertexDecoder, BatchRotationAndSaveLoad) {
  for (bool grid : {false, true}) {
    torch::manual_seed(7);
    auto c = CanonicalTinyVertex();
    if (grid) c = WithGridState(c);
    Predictor p(c);
    auto shape = RandomShape(1);
    auto m = torch::randn({3, 6, 6}) * 0.02;
    auto batched = p.Rollout(shape, m);
    for (int b = 0; b < 3; ++b) {
      EXPECT_TRUE(torch::allclose(batched.slice(0, b, b + 1),
                                  p.Rollout(shape, m.slice(0, b, b + 1)), 1e-5, 1e-5))
          << b;
    }
    // equivariance: the hand offsets are turned with the inputs
    p.To(torch::kFloat64);
    auto s64 = RandomShape(2, torch::kFloat64);
    auto m64 = torch::randn({2, 5, 6}, torch::kFloat64) * 0.02;
    auto base = p.Rollout(s64, m64);
    for (double a : {0.7, -2.9}) {
      auto turned = p.Rollout(Turn(s64, a, {0}), Turn(m64, a, {0, 3}));
      EXPECT_LT((turned - Turn(base, a, {0})).abs().max().item<double>(), 1e-10) << a;
    }
    auto dir = TempDir(grid ? "grid_model" : "vertex_model");
    p.To(torch::kFloat32);
    p.Save(dir, {});
    Predictor q = Predictor::Load(dir);
    EXPECT_EQ(q.config().decoder, "vertex");
    EXPECT_EQ(q.config().recurrent, c.recurrent);
    EXPECT_TRUE(torch::equal(p.Final(shape, m), q.Final(shape, m)));
    auto j = nlohmann::json::parse(ReadFileBytes(dir + "/model.json"));
    j["config"]["vertex_hidden"] = 9;
    AtomicWriteString(dir + "/model.json", j.dump());
    EXPECT_THROWS_MESSAGE(Predictor::Load(dir), InputError,
                          "the config does not match the weights");
    fs::remove_all(dir);
  }
}

TEST(GridState, ConfigIsCheckedAndRoundTrips) {
  auto c = PredictorConfig::Grid();
  EXPECT_EQ(c.recurrent, "conv");
  EXPECT_EQ(c.decoder, "vertex");
  EXPECT_FALSE(c.skip);
  EXPECT_EQ(c.StateSize(), c.map_channels * c.map_size * c.map_size);
  EXPECT_EQ(PredictorConfig::FromJson(c.ToJson()).recurrent, "conv");
  // models written without the field have the paper's LSTM
  auto old = PredictorConfig::Vertex().ToJson();
  old.erase("recurrent");
  EXPECT_EQ(PredictorConfig::FromJson(old).recurrent, "lstm");
  PredictorConfig bad = c;
  bad.recurrent = "gru";
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "PredictorConfig.recurrent must be lstm or conv, got 'gru'");
  bad = c;
  bad.skip = true;
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "PredictorConfig.skip: the grid state (conv) has no encoder feature maps");
  for (int side : {1, 6, 32}) {
    bad = c;
    bad.map_size = side;
    EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                          "PredictorConfig.map_size must be 2, 4, 8 or 16");
  }
  bad = PredictorConfig::Compact();
  bad.recurrent = "conv";
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "the grid state (conv) needs the vertex decoder");
  torch::manual_seed(3);
  ShapeNet net(c);
  // state convolutions 2592 + 8208, gates' inputs 832 + 512, recurrence 9216, map 2320 + 1024,
  // per-vertex layers 768 + 512 + 4160 + 195
  EXPECT_EQ(net->ParameterCount(), 30339);
  torch::NoGradGuard ng;
  auto shape = RandomShape(2);
  auto m = torch::randn({2, 5, 6}) * 0.01;
  EXPECT_EQ(net->forward(shape, m).sizes(), (std::vector<int64_t>{2, 5, 1024, 3}));
  auto in = net->ToCanonical(shape, m);
  EXPECT_THROWS_MESSAGE(net->Latents(net->Encode(in.shape), in.motions), std::logic_error,
                        "the grid state needs the shape");
}

// The first frame's state, computed from the definition cell by cell (each cell's start
// position the mean of its 8 x 8 vertices; the gates input, forget, cell, output; a 3x3
// recurrence with zeros outside the grid), against the net's batched recurrence.
TEST(GridState, TheFirstFrameIsAConvLstmStepOnTheCells) {
  torch::manual_seed(12);
  PredictorConfig config = TinyGrid();  // 4 channels on a 4 x 4 grid, hand 1 holds nothing
  ShapeNet net(config);
  net->to(torch::kFloat64);
  torch::NoGradGuard ng;
  auto shape = RandomShape(1, torch::kFloat64);  // hand 0 holds vertex 0
  auto m = torch::randn({1, 3, 6}, torch::kFloat64) * 0.05;
  m.slice(2, 3, 6).zero_();
  auto state0 = net->Encode(shape);
  auto states = net->Latents(state0, m, shape);
  const int cm = 4, ms = 4, cell = 8;
  ASSERT_EQ(states.sizes(), (std::vector<int64_t>{1, 3, cm * ms * ms}));
  auto params = net->named_parameters();
  auto w_m = params["cell_motion.weight"], b_m = params["cell_motion.bias"];
  auto w_h = params["cell_hands.weight"], w_r = params["cell_recurrent.weight"];
  auto h0 = state0.view({cm, ms, ms}), h1 = states[0][0].view({cm, ms, ms});
  auto xyz = shape[0];
  double max_err = 0;
  for (int p = 0; p < ms; ++p) {
    for (int q = 0; q < ms; ++q) {
      double centre[3] = {0, 0, 0};
      for (int i = p * cell; i < (p + 1) * cell; ++i) {
        for (int j = q * cell; j < (q + 1) * cell; ++j) {
          for (int k = 0; k < 3; ++k) centre[k] += xyz[32 * i + j][k].item<double>();
        }
      }
      double feature[8] = {0, 0, 0, 0, 0, 0, 0, std::sqrt(1e-6)};  // hand 1: no offset
      double len2 = 0;
      for (int k = 0; k < 3; ++k) {
        feature[k] = xyz[0][k].item<double>() + m[0][0][k].item<double>() - centre[k] / 64;
        len2 += feature[k] * feature[k];
      }
      feature[3] = std::sqrt(len2 + 1e-6);
      std::vector<double> a(4 * cm);
      for (int g = 0; g < 4 * cm; ++g) {
        a[g] = b_m[g].item<double>();
        for (int k = 0; k < 6; ++k)
          a[g] += w_m[g][k].item<double>() * 50 * m[0][0][k].item<double>();
        for (int k = 0; k < 8; ++k) a[g] += w_h[g][k].item<double>() * feature[k];
        for (int c = 0; c < cm; ++c) {
          for (int dp = -1; dp <= 1; ++dp) {
            for (int dq = -1; dq <= 1; ++dq) {
              if (p + dp < 0 || p + dp >= ms || q + dq < 0 || q + dq >= ms) continue;
              a[g] +=
                  w_r[g][c][dp + 1][dq + 1].item<double>() * h0[c][p + dp][q + dq].item<double>();
            }
          }
        }
      }
      auto sig = [](double x) { return 1 / (1 + std::exp(-x)); };
      for (int c = 0; c < cm; ++c) {
        double c1 =
            sig(a[cm + c]) * h0[c][p][q].item<double>() + sig(a[c]) * std::tanh(a[2 * cm + c]);
        double want = sig(a[3 * cm + c]) * std::tanh(c1);
        max_err = std::max(max_err, std::abs(want - h1[c][p][q].item<double>()));
      }
    }
  }
  EXPECT_LT(max_err, 1e-12);
}

// Inference runs the recurrence in one fused pass per frame (GridRecurrenceNoGrad); it must give
// the autograd loop's states, for every start-state option, both precisions and a batch.
TEST(GridState, WithoutAutogradTheStatesAreTheAutogradLoops) {
  for (InitState init : {InitState::kBoth, InitState::kHidden, InitState::kCell}) {
    for (auto dtype : {torch::kFloat64, torch::kFloat32}) {
      torch::manual_seed(21);
      PredictorConfig config = TinyGrid();
      config.init_state = init;
      ShapeNet net(config);
      net->to(dtype);
      auto shape = RandomShape(3, dtype);
      auto m = torch::randn({3, 9, 6}, dtype) * 0.05;
      auto with_grad = net->Latents(net->Encode(shape), m, shape);
      ASSERT_TRUE(with_grad.requires_grad());
      torch::NoGradGuard ng;
      auto fused = net->Latents(net->Encode(shape), m, shape);
      ASSERT_EQ(fused.sizes(), with_grad.sizes());
      const double tolerance = dtype == torch::kFloat64 ? 1e-12 : 1e-5;
      EXPECT_LT((fused - with_grad).abs().max().item<double>(), tolerance)
          << "init " << static_cast<int>(init) << (dtype == torch::kFloat64 ? " f64" : " f32");
    }
  }
}

// With the canonical heading the prediction of a rotated scene is the rotated prediction,
// for any angle (checked directly, not through the code's own rotation helper); without it
// a random net is not.
TEST(Predictor, CanonicalHeadingMakesPredictionsRotationEquivariant) {
  torch::manual_seed(9);
  auto shape = RandomShape(2, torch::kFloat64);
  auto m = torch::randn({2, 5, 6}, torch::kFloat64) * 0.02;
  for (bool canonical : {true, false}) {
    PredictorConfig config = PredictorConfig::Tiny();
    config.canonical_heading = canonical;
    Predictor p(config);
    p.To(torch::kFloat64);
    auto base = p.Rollout(shape, m);
    double worst = 0;
    for (double a : {0.7, 2.0, -2.9}) {
      auto turned = p.Rollout(Turn(shape, a, {0}), Turn(m, a, {0, 3}));
      worst = std::max(worst, (turned - Turn(base, a, {0})).abs().max().item<double>());
    }
    if (canonical) {
      EXPECT_LT(worst, 1e-10);
    } else {
      EXPECT_GT(worst, 1e-3);
    }
  }
  // a window in which no hand moves keeps its orientation: the net sees the input as it is
  PredictorConfig config = PredictorConfig::Tiny();
  config.canonical_heading = true;
  Predictor still(config);
  PredictorConfig plain_config = PredictorConfig::Tiny();
  Predictor plain(plain_config);
  still.To(torch::kFloat64);
  plain.To(torch::kFloat64);
  torch::NoGradGuard no_grad;
  auto sp = still.net()->parameters(), pp = plain.net()->parameters();
  for (size_t k = 0; k < sp.size(); ++k) sp[k].copy_(pp[k]);
  auto zero = torch::zeros({2, 5, 6}, torch::kFloat64);
  EXPECT_TRUE(torch::allclose(still.Rollout(shape, zero), plain.Rollout(shape, zero)));
}

TEST(Predictor, BatchEqualsTrajectoriesRunOneAtATime) {
  torch::manual_seed(6);
  Predictor p(PredictorConfig::Compact());
  auto shape = RandomShape(1);
  auto m = torch::randn({3, 7, 6}) * 0.02;
  auto batched = p.Rollout(shape, m);
  for (int b = 0; b < 3; ++b) {
    auto one = p.Rollout(shape, m.slice(0, b, b + 1));
    EXPECT_TRUE(torch::allclose(batched.slice(0, b, b + 1), one, 1e-5, 1e-5)) << b;
  }
  EXPECT_TRUE(torch::allclose(p.Final(shape, m), batched.select(1, 6), 1e-5, 1e-6));
}

TEST(Predictor, SettleFramesAreFedAsZeros) {
  HandMotions hm(4);
  for (int f = 0; f < 4; ++f) hm[f] = {Eigen::Vector3d(0.01 * f, 0.02, -0.01), Eigen::Vector3d(0.0, 0.0, 0.0)};
  auto m = MotionInput(hm, 3);
  ASSERT_EQ(m.sizes(), (std::vector<int64_t>{1, 7, 6}));
  EXPECT_EQ(m.slice(1, 4, 7).abs().sum().item<double>(), 0.0);
  EXPECT_FLOAT_EQ(m[0][2][0].item<float>(), 0.02f);
  // the world-frame API with settle frames equals the explicit zero rows
  torch::manual_seed(7);
  Predictor p(PredictorConfig::Tiny());
  Points flat = FlatCloth();
  HandMotions world(4);
  for (int f = 0; f < 4; ++f) world[f] = {Eigen::Vector3d(0.002, 0.0, 0.001), Eigen::Vector3d::Zero()};
  auto a = p.PredictWorld(flat, {0, -1}, world, 3, true);
  HandMotions padded = world;
  padded.resize(7, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  auto b = p.PredictWorld(flat, {0, -1}, padded, 0, true);
  ASSERT_EQ(a.size(), 7u);
  ASSERT_EQ(b.size(), 7u);
  EXPECT_LT((a[6] - b[6]).cwiseAbs().maxCoeff(), 1e-6);
  auto last = p.PredictWorld(flat, {0, -1}, world, 3, false);
  ASSERT_EQ(last.size(), 1u);
  EXPECT_LT((last[0] - a[6]).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(Predictor, BadInputsAreInputErrors) {
  Predictor p(PredictorConfig::Tiny());
  auto shape = RandomShape(1);
  EXPECT_THROWS_MESSAGE(p.Rollout(shape, torch::zeros({1, 5, 4})), InputError,
                        "motions: expected [B, T, 6]");  // wrong width
  auto nan = torch::zeros({1, 5, 6});
  nan[0][2][1] = std::nan("");
  EXPECT_THROWS_MESSAGE(p.Rollout(shape, nan), InputError, "motions: not finite");
  EXPECT_THROWS_MESSAGE(p.Rollout(torch::zeros({1, 1000, 5}), torch::zeros({1, 5, 6})), InputError,
                        "shape: expected [B, 1024, 5], got [1, 1000, 5]");
  EXPECT_THROWS_MESSAGE(p.Rollout(shape, torch::zeros({1, 5, 6}), {5}), InputError,
                        "frame 5 is outside the 5 predicted frames");  // frame out of range
  EXPECT_THROWS_MESSAGE(p.Rollout(RandomShape(2), torch::zeros({3, 5, 6})), InputError,
                        "shape batch 2 differs from the 3 motion sequences");
  EXPECT_THROWS_MESSAGE(ShapeInput(FlatCloth(), {1024, -1}), InputError,
                        "vertex 1024 is not on the 32x32 cloth");
  HandMotions hm(2, {Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d::Zero()});
  EXPECT_THROWS_MESSAGE(MotionInput(hm), InputError, "motions: frame 0 hand 0 is not finite");
  HandMotions second(2, {Eigen::Vector3d::Zero(), Eigen::Vector3d(0.01, 0, 0)});
  EXPECT_THROWS_MESSAGE(p.PredictWorld(FlatCloth(), {0, -1}, second, 0, false), InputError,
                        "moves hand 1, which holds nothing");
}

TEST(Predictor, SaveLoadRoundTripAndForeignModels) {
  torch::manual_seed(8);
  Predictor p(PredictorConfig::Tiny());
  auto dir = TempDir("model");
  p.Save(dir, {});
  Predictor q = Predictor::Load(dir);
  auto shape = RandomShape(1);
  auto m = torch::randn({1, 5, 6}) * 0.01;
  EXPECT_TRUE(torch::equal(p.Final(shape, m), q.Final(shape, m)));
  EXPECT_EQ(q.config().preset, "tiny");
  // a config that does not match the weights
  auto j = nlohmann::json::parse(ReadFileBytes(dir + "/model.json"));
  j["config"]["latent"] = 9;
  AtomicWriteString(dir + "/model.json", j.dump());
  EXPECT_THROWS_MESSAGE(Predictor::Load(dir), InputError,
                        "enc_dense.weight has shape [8, 8], the config expects [9, 8]");
  // another kind of model
  nn::ModelInfo other;
  other.kind = "vtm";
  nn::SaveModel(dir, *p.net(), other);
  EXPECT_THROWS_MESSAGE(Predictor::Load(dir), InputError, "is a 'vtm' model, expected 'predictor'");
  EXPECT_THROWS_MESSAGE(Predictor::Load(dir + "/missing"), InputError,
                        "missing: no such directory");
  fs::remove_all(dir);
}

TEST(Training, AStepLowersTheLossOnAFixedBatch) {
  torch::manual_seed(9);
  auto ex = SyntheticExamples(4, 12, 3, 1);
  std::vector<const ManipulationExample*> group;
  for (auto& e : ex) group.push_back(&e);
  Rng rng(1);
  Batch b = MakeBatch(group, &rng, true, 0);
  ShapeNet net(PredictorConfig::Tiny());
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
  auto eval = [&] {
    torch::NoGradGuard ng;
    return MaskedMse(net->forward(b.shape, b.motions), b).item<double>();
  };
  double before = eval();
  std::vector<double> losses;
  for (int s = 0; s < 30; ++s) {
    adam.zero_grad();
    auto loss = MaskedMse(net->forward(b.shape, b.motions), b);
    loss.backward();
    adam.step();
    losses.push_back(eval());
  }
  EXPECT_LT(losses.front(), before);        // one step lowers the loss
  EXPECT_LT(losses.back(), 0.85 * before);  // and 30 steps lower it clearly
}

TEST(Training, SampledFramesLossPicksEachExamplesOwnFrames) {
  torch::manual_seed(4);
  // examples of different lengths, so their last target frames differ within the padded batch
  auto a = SyntheticExamples(1, 12, 3, 21), c = SyntheticExamples(1, 7, 2, 22);
  std::vector<const ManipulationExample*> group{&a[0], &c[0]};
  Rng rng(2);
  Batch b = MakeBatch(group, &rng, false, 0, 0);   // start 0: windows of 11 and 6 frames
  ASSERT_EQ(b.motions.size(1), 11);
  ShapeNet net(PredictorConfig::Tiny());
  torch::NoGradGuard ng;
  auto all = net->forward(b.shape, b.motions);    // [2, 11, 1024, 3]
  // one frame per example = each example's own last frame (10 and 5), by hand
  double by_hand = 0.5 * ((all[0][10] - b.target[0][10]).pow(2).mean().item<double>() +
                          (all[1][5] - b.target[1][5]).pow(2).mean().item<double>());
  Rng r(3);
  EXPECT_NEAR(SampledFramesLoss(net, b, {1}, &r).item<double>(), by_hand, 1e-6 * by_hand);
  // many sampled frames estimate the per-example mean of all frames
  double mean_all = 0.5 * ((all[0] - b.target[0]).pow(2).mean().item<double>() +
                           (all[1].slice(0, 0, 6) - b.target[1].slice(0, 0, 6))
                               .pow(2).mean().item<double>());
  double sampled = SampledFramesLoss(net, b, {4000}, &r).item<double>();
  EXPECT_NEAR(sampled, mean_all, 0.05 * mean_all);
}

TEST(Training, SampledLossOverSomeVerticesAndAsADistance) {
  torch::manual_seed(9);
  auto a = SyntheticExamples(1, 12, 3, 23), c = SyntheticExamples(1, 7, 2, 24);
  std::vector<const ManipulationExample*> group{&a[0], &c[0]};
  Rng rng(2);
  Batch b = MakeBatch(group, &rng, false, 0, 0);   // windows of 11 and 6 frames
  ShapeNet net(TinyVertex());
  torch::NoGradGuard ng;
  auto all = net->forward(b.shape, b.motions);
  auto d0 = all[0][10] - b.target[0][10], d1 = all[1][5] - b.target[1][5];   // last frames
  const double mse = 0.5 * (d0.pow(2).mean().item<double>() + d1.pow(2).mean().item<double>());
  // all 1024 vertices draw nothing: the same loss as no subset
  Rng r1(3), r2(3);
  EXPECT_EQ(SampledFramesLoss(net, b, {1, 1024}, &r1).item<double>(),
            SampledFramesLoss(net, b, {1, 0}, &r2).item<double>());
  // 64 vertices a step estimate the mean over all of them, without bias
  Rng r(4);
  double sum = 0;
  const int draws = 400;
  for (int k = 0; k < draws; ++k) sum += SampledFramesLoss(net, b, {1, 64}, &r).item<double>();
  EXPECT_NEAR(sum / draws, mse, 0.05 * mse);
  // the distance: the mean over vertices of |prediction - target|, by hand
  const double distance = 0.5 * (d0.pow(2).sum(-1).sqrt().mean().item<double>() +
                                 d1.pow(2).sum(-1).sqrt().mean().item<double>());
  EXPECT_NEAR(SampledFramesLoss(net, b, {1, 0, true}, &r).item<double>(), distance,
              1e-5 * distance);
}

TEST(Training, VertexSubsetAndDistanceLossNeedSampledFrames) {
  TrainOptions o;
  o.loss_vertices = 256;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument, "TrainOptions.loss_vertices needs loss_frames > 0");
  o.loss_frames = 8;
  o.Validate();
  o.loss_vertices = 1025;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument, "TrainOptions.loss_vertices must be in [0, 1024]");
  o.loss_vertices = 0;
  o.loss_frames = 0;
  o.distance_loss = true;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument, "TrainOptions.distance_loss needs loss_frames > 0");
}

TEST(Training, ReconstructionLossIsTheAutoencodersErrorAndTrainingLowersIt) {
  torch::manual_seed(5);
  auto ex = SyntheticExamples(3, 10, 2, 31);
  std::vector<const ManipulationExample*> group;
  for (auto& e : ex) group.push_back(&e);
  Rng rng(1);
  Batch b = MakeBatch(group, &rng, false, 0);
  ShapeNet net(PredictorConfig::Tiny());  // plain heading: Decode(Encode(x)) against x by hand
  auto recon = [&] {
    torch::NoGradGuard ng;
    auto xyz = b.shape.slice(2, 0, 3);
    return (net->Decode(net->Encode(b.shape)) - xyz).pow(2).mean().item<double>();
  };
  const double before = recon();
  EXPECT_NEAR(ReconstructionMse(net, b).item<double>(), before, 1e-6 * before);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
  for (int s = 0; s < 40; ++s) {
    adam.zero_grad();
    ReconstructionMse(net, b).backward();
    adam.step();
  }
  EXPECT_LT(recon(), 0.5 * before);
  // in the canonical frame the reconstruction is turned back: it is compared in the caller's
  auto canon_config = PredictorConfig::Tiny();
  canon_config.canonical_heading = true;
  ShapeNet canon(canon_config);
  torch::NoGradGuard ng;
  auto in = canon->ToCanonical(b.shape, b.motions);
  auto back = canon->FromCanonical(canon->Decode(canon->Encode(in.shape)).unsqueeze(1), in.heading);
  double by_hand = (back.squeeze(1) - b.shape.slice(2, 0, 3)).pow(2).mean().item<double>();
  EXPECT_NEAR(ReconstructionMse(canon, b).item<double>(), by_hand, 1e-6 * by_hand);
}

TEST(Training, ReconstructionLossNeedsDirectDecoding) {
  auto train = SyntheticExamples(3, 10, 2, 41), val = SyntheticExamples(1, 10, 2, 42);
  TrainOptions o;
  o.epochs = 1;
  o.progress = false;
  o.reconstruction_weight = 1.0;
  auto residual = PredictorConfig::Tiny();
  residual.residual = true;
  auto dir = TempDir("recon");
  try {
    TrainPredictor(residual, train, val, o, dir, false);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("direct decoding"), std::string::npos) << e.what();
  }
  o.reconstruction_weight = -1;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "TrainOptions.reconstruction_weight must be >= 0");
  fs::remove_all(dir);
}

TEST(Examples, BatchRotatesMeshesAndMotionsTogether) {
  auto ex = SyntheticExamples(1, 10, 2, 3);
  std::vector<const ManipulationExample*> group{&ex[0]};
  Rng r1(4), r2(4);
  Batch plain = MakeBatch(group, &r1, false, 0, 2);
  Batch turned = MakeBatch(group, &r2, true, 0, 2);
  ASSERT_EQ(plain.motions.sizes(), turned.motions.sizes());
  EXPECT_EQ(plain.motions.size(1), 7);  // n = 9 motions, start 2
  // same lengths and z untouched, same norms of the per-hand motions
  EXPECT_TRUE(torch::allclose(plain.target.select(3, 2), turned.target.select(3, 2), 1e-5, 1e-6));
  auto pn = plain.motions.reshape({1, 7, 2, 3}).norm(2, -1);
  auto tn = turned.motions.reshape({1, 7, 2, 3}).norm(2, -1);
  EXPECT_TRUE(torch::allclose(pn, tn, 1e-5, 1e-7));
  EXPECT_FALSE(torch::allclose(plain.target, turned.target, 1e-3, 1e-3));
  // flags at the start frame: hand 0's grasped vertex
  EXPECT_EQ(plain.shape.select(2, 3).sum().item<double>(), 1.0);
}

TEST(Examples, FromSequenceUsesTheManipulationFrame) {
  Sequence seq;
  const int frames = 6;
  Points flat = FlatCloth();
  for (int f = 0; f < frames; ++f) {
    for (int v = 0; v < kVertices; ++v) {
      seq.positions.push_back(flat(v, 0) + 0.1f);  // shifted by 10 cm in x
      seq.positions.push_back(flat(v, 1));
      seq.positions.push_back(0.001f * f);
    }
    int16_t g = f < 3 ? 0 : -1;
    seq.grasped.insert(seq.grasped.end(), {g, -1});
    for (int k = 0; k < 6; ++k) seq.motions.push_back(k == 2 && f < 2 ? 0.001f : 0.0f);
  }
  seq.spans.push_back({0, 2});
  seq.spans.push_back({2, 5});
  ManipulationExample e = ExampleFromSequence(seq, 1);
  EXPECT_EQ(e.frames(), 4);
  EXPECT_EQ(e.steps(), 3);
  EXPECT_NEAR(e.positions[0].select(1, 0).mean().item<double>(), 0.0, 1e-5);
  EXPECT_NEAR(e.positions[0][kVertices - 1][0].item<double>(), 0.7, 1e-5);
  EXPECT_EQ(e.grasped[0][0].item<int64_t>(), 0);
  EXPECT_EQ(e.grasped[1][0].item<int64_t>(), -1);
  EXPECT_THROWS_MESSAGE(ExampleFromSequence(seq, 2), InputError, "no manipulation 2");
}

TEST(Training, TrainsSavesAndResumes) {
  auto train = SyntheticExamples(6, 10, 2, 11);
  auto val = SyntheticExamples(2, 10, 2, 12);
  TrainOptions o;
  o.epochs = 2;
  o.batch = 3;
  o.progress = false;
  auto dir = TempDir("train");
  TrainSummary s = TrainPredictor(PredictorConfig::Tiny(), train, val, o, dir, false, "synthetic");
  EXPECT_EQ(s.epochs, 2);
  EXPECT_EQ(s.steps, 4);
  Predictor p = Predictor::Load(dir);
  EXPECT_EQ(p.info().dataset_id, "synthetic");
  EXPECT_THROWS_MESSAGE(TrainPredictor(PredictorConfig::Tiny(), train, val, o, dir, false),
                        InputError, "already holds a training checkpoint: pass --resume");
  o.epochs = 3;
  TrainSummary r = TrainPredictor(PredictorConfig::Tiny(), train, val, o, dir, true);
  EXPECT_EQ(r.epochs, 3);
  EXPECT_EQ(r.steps, 6);
  EXPECT_THROWS_MESSAGE(TrainPredictor(PredictorConfig::Compact(), train, val, o, dir, true),
                        InputError, "the config does not match the weights");
  std::ifstream log(dir + "/train_log.csv");
  int lines = 0;
  for (std::string l; std::getline(log, l);) ++lines;
  EXPECT_EQ(lines, 4);  // header + 3 epochs
  fs::remove_all(dir);
}

TEST(Training, VertexNetTrainsWithBucketsAndResumesExactly) {
  for (const PredictorConfig& config : {TinyVertex(), TinyGrid()}) {
    auto train = SyntheticExamples(8, 14, 3, 51), val = SyntheticExamples(2, 14, 3, 52);
    TrainOptions o;
    o.epochs = 2;
    o.batch = 2;
    o.bucket = 2;
    o.loss_frames = 3;
    o.progress = false;
    auto once = TempDir("vertex_once"), twice = TempDir("vertex_twice");
    TrainSummary a = TrainPredictor(config, train, val, o, once, false);
    EXPECT_EQ(a.steps, 8);
    o.epochs = 1;
    TrainPredictor(config, train, val, o, twice, false);
    o.epochs = 2;
    TrainSummary b = TrainPredictor(config, train, val, o, twice, true);
    EXPECT_EQ(b.steps, 8);
    EXPECT_DOUBLE_EQ(a.best_val_loss, b.best_val_loss);
    auto shape = RandomShape(1);
    auto m = torch::randn({1, 5, 6}) * 0.01;
    Predictor pa = Predictor::Load(once), pb = Predictor::Load(twice);
    EXPECT_TRUE(torch::equal(pa.Final(shape, m), pb.Final(shape, m)));
    // the reconstruction loss is refused: the decoder outputs s_i plus a change
    o.reconstruction_weight = 1;
    EXPECT_THROWS_MESSAGE(TrainPredictor(config, train, val, o, TempDir("vertex_recon"), false),
                          InputError, "--reconstruction-weight needs direct decoding");
    fs::remove_all(once);
    fs::remove_all(twice);
  }
}

TEST(Training, BucketingCutsPaddingAndProfileCountsTheParts) {
  auto train = SyntheticExamples(32, 40, 4, 61);
  TrainOptions o;
  o.batch = 4;
  o.loss_frames = 2;
  o.steps_per_epoch = 8;
  TrainingProfile plain = ProfileTraining(TinyVertex(), train, o, 8);
  o.bucket = 8;
  TrainingProfile bucketed = ProfileTraining(TinyVertex(), train, o, 8);
  EXPECT_EQ(plain.steps, 8);
  EXPECT_GT(plain.padded_fraction, 0.2);                // random starts: windows of 1..39
  EXPECT_LT(bucketed.padded_fraction, 0.5 * plain.padded_fraction);
  // windows from the same distribution (uniform starts): means of 32 windows of 1..39 frames
  EXPECT_NEAR(bucketed.mean_window, plain.mean_window, 0.3 * plain.mean_window);
  for (double t : {plain.encoder, plain.lstm, plain.decoder, plain.backward, plain.update}) {
    EXPECT_GT(t, 0);
  }
  EXPECT_NEAR(plain.total(), plain.batch + plain.encoder + plain.lstm + plain.decoder +
                                 plain.backward + plain.update, 1e-12);
  EXPECT_EQ(plain.ToJson()["steps"], 8);
  EXPECT_THROWS_MESSAGE(ProfileTraining(TinyVertex(), train, o, 0), InputError,
                        "--profile-steps must be >= 1");
}

TEST(Evaluate, KinematicBaselineMovesOnlyTheHeldVertices) {
  auto ex = SyntheticExamples(1, 12, 2, 71)[0];
  auto k = KinematicPrediction(ex, 2, 5);
  auto moved = ex.motions.slice(0, 2, 7).sum(0).reshape({2, 3});
  const int64_t v0 = ex.grasped[2][0].item<int64_t>();
  ASSERT_GE(v0, 0);
  EXPECT_TRUE(torch::allclose(k[v0], ex.positions[2][v0] + moved[0], 1e-6, 1e-6));
  auto rest = torch::ones({kVertices}, torch::kBool);
  rest[v0] = false;
  const int64_t v1 = ex.grasped[2][1].item<int64_t>();
  if (v1 >= 0) rest[v1] = false;
  EXPECT_TRUE(torch::equal(k.index({rest}), ex.positions[2].index({rest})));
  torch::manual_seed(10);
  Predictor p(PredictorConfig::Tiny());
  auto all = SyntheticExamples(3, 12, 2, 13);
  HorizonStats s = EvaluateHorizon(p, all, 50, 1);  // whole examples from frame 0
  double by_hand = 0;
  for (const auto& e : all) {
    auto d = KinematicPrediction(e, 0, e.steps()) - e.positions[e.steps()];
    by_hand += d.pow(2).sum(-1).sqrt().mean().item<double>() / 1.4 / 3;
  }
  EXPECT_NEAR(s.kinematic_mean, by_hand, 1e-6);
  EXPECT_LT(s.kinematic_mean, s.still_mean);  // the corners follow the hands
}

TEST(Evaluate, HorizonProtocolAndShortExamples) {
  torch::manual_seed(10);
  Predictor p(PredictorConfig::Tiny());
  auto ex = SyntheticExamples(3, 12, 2, 13);
  HorizonStats a = EvaluateHorizon(p, ex, 5, 1);
  HorizonStats b = EvaluateHorizon(p, ex, 50, 1);  // longer than the examples: whole example
  EXPECT_EQ(a.count, 3);
  EXPECT_GT(a.mean, 0);
  auto along = ErrorAlong(p, ex[0]);
  EXPECT_EQ(along.size(), 11u);
  double mean_last = 0;
  for (const auto& e : ex) mean_last += ErrorAlong(p, e).back() / 3;
  EXPECT_NEAR(b.mean, mean_last, 1e-5);
  // the "nothing moves" baseline of the whole examples: s_0 against s_n, by hand
  double still = 0;
  for (const auto& e : ex) {
    auto d = e.positions[e.steps()] - e.positions[0];
    still += d.pow(2).sum(-1).sqrt().mean().item<double>() / 1.4 / 3;
  }
  EXPECT_GT(still, 0);
  EXPECT_NEAR(b.still_mean, still, 1e-6);
}

}  // namespace
}  // namespace refold::predict
