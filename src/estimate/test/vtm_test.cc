#include "estimate/vtm.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/symmetry.h"
#include "core/test/expect_throws_message.h"
#include "estimate/test/test_shapes.h"
#include "nn/checkpoint.h"

namespace refold::estimate {
namespace {
namespace fs = std::filesystem;

VtmConfig Tiny() {
  VtmConfig c;
  c.preset = "custom";
  c.hidden = {16, 8};
  c.storage = "float32";
  return c;
}

VoxelGrid RandomGrid(uint64_t seed, double density) {
  Rng rng(seed);
  VoxelGrid g;
  for (auto& v : g.data) v = rng.Uniform() < density ? 1 : 0;
  return g;
}

std::string TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("refold_vtm_test_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  return d.string();
}

TEST(VtmConfig, PresetsAndParameterCounts) {
  EXPECT_EQ(VtmConfig::Paper().hidden, (std::vector<int>{4096, 4096, 4096, 4096}));
  // compact fits the 40 MB budget as fp16
  EXPECT_LT(VtmConfig::Compact().ParameterCount() * 2, 40'000'000);
  VtmNet net(Tiny());
  long n = 0;
  for (const auto& p : net->parameters()) n += p.numel();
  EXPECT_EQ(n, Tiny().ParameterCount());
  EXPECT_THROWS_MESSAGE(VtmConfig::FromPreset("huge"), std::invalid_argument,
                        "unknown VtM preset 'huge' (expected paper, compact, conv or tiny)");
  VtmConfig bad = Tiny();
  bad.hidden = {};
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "VtmConfig.hidden must name at least one layer");
  EXPECT_EQ(VtmConfig::FromJson(Tiny().ToJson()).hidden, Tiny().hidden);
  EXPECT_THROWS_MESSAGE(VtmConfig::FromJson({{"hidden", "wide"}}), InputError,
                        "VtM config: hidden must be an array of at most 16 whole numbers");
}

TEST(VtmNet, SparseFirstLayerEqualsDenseInForwardAndGradient) {
  torch::manual_seed(1);
  VtmNet net(Tiny());
  std::vector<VoxelGrid> grids = {RandomGrid(1, 0.01), RandomGrid(2, 0.05), VoxelGrid{},
                                  RandomGrid(3, 0.002)};
  std::vector<const VoxelGrid*> ptrs;
  for (auto& g : grids) ptrs.push_back(&g);
  SparseVoxels sparse = ToSparse(ptrs);
  torch::Tensor dense = ToDense(ptrs);
  torch::Tensor a = net->FirstLayerSparse(sparse), b = net->FirstLayerDense(dense);
  // normalized error bound (ggml style)
  EXPECT_LT(((a - b).norm() / b.norm()).item<double>(), 1e-6);
  // the empty grid gives the bias
  EXPECT_TRUE(torch::allclose(a[2], net->input_bias, 1e-6, 1e-7));

  // gradients through the whole net, both paths
  torch::Tensor target = torch::randn({4, kVertices, 3});
  auto loss_of = [&](const VtmOutput& out) { return MinLabelingNll(out, target).sum(); };
  net->zero_grad();
  loss_of(net->Forward(sparse)).backward();
  torch::Tensor g_sparse = net->input_weight.grad().to_dense().clone();
  torch::Tensor gb_sparse = net->input_bias.grad().clone();
  net->zero_grad();
  loss_of(net->ForwardDense(dense)).backward();
  torch::Tensor g_dense = net->input_weight.grad().clone();
  EXPECT_LT(((g_sparse - g_dense).norm() / g_dense.norm()).item<double>(), 1e-5);
  EXPECT_TRUE(torch::allclose(gb_sparse, net->input_bias.grad(), 1e-4, 1e-6));
  // rows of empty voxels get no gradient
  int row = -1;
  for (int k = 0; k < kVtmInputs && row < 0; ++k) {
    bool any = false;
    for (auto& g : grids) any |= g.data[k] != 0;
    if (!any) row = k;
  }
  ASSERT_GE(row, 0);
  EXPECT_EQ(g_sparse[row].abs().sum().item<double>(), 0.0);
}

VtmConfig TinyConv() {
  VtmConfig c = Tiny();
  c.encoder = "conv";
  c.conv_channels = {4, 6};
  c.hint_inputs = true;
  return c;
}

TEST(VtmConfig, ConvEncoderConfigRoundTripsAndIsChecked) {
  const VtmConfig conv = VtmConfig::FromPreset("conv");
  EXPECT_EQ(conv.encoder, "conv");
  EXPECT_EQ(conv.hidden, VtmConfig::Compact().hidden);
  EXPECT_LT(conv.ParameterCount() * 2, 40'000'000);
  const VtmConfig back = VtmConfig::FromJson(TinyConv().ToJson());
  EXPECT_EQ(back.encoder, "conv");
  EXPECT_EQ(back.conv_channels, (std::vector<int>{4, 6}));
  // a dense model's file has no encoder field and reads as dense
  EXPECT_FALSE(Tiny().ToJson().contains("encoder"));
  EXPECT_EQ(VtmConfig::FromJson(Tiny().ToJson()).encoder, "dense");
  nlohmann::json j = TinyConv().ToJson();
  j["encoder"] = "graph";
  EXPECT_THROWS_MESSAGE(VtmConfig::FromJson(j), InputError,
                        "VtM config: VtmConfig.encoder must be \"dense\" or \"conv\"");
  VtmConfig bad = TinyConv();
  bad.conv_channels = {};
  EXPECT_THROWS_MESSAGE(bad.Validate(), std::invalid_argument,
                        "VtmConfig.conv_channels must name 1 to 5 convolutions");
  VtmNet net(TinyConv());
  long n = 0;
  for (const auto& p : net->parameters()) n += p.numel();
  EXPECT_EQ(n, TinyConv().ParameterCount());
  EXPECT_FALSE(net->input_weight.defined());
}

// The conv encoder's input image, laid out by hand from the grid's (x, y, z) cells: channel z,
// row x, column y.
torch::Tensor HeightBinImage(const VoxelGrid& g) {
  torch::Tensor img = torch::zeros({1, kVoxels, kVoxels, kVoxels});
  auto a = img.accessor<float, 4>();
  for (int x = 0; x < kVoxels; ++x)
    for (int y = 0; y < kVoxels; ++y)
      for (int z = 0; z < kVoxels; ++z) a[0][z][x][y] = g.data[(x * kVoxels + y) * kVoxels + z];
  return img;
}

TEST(VtmNet, ConvEncoderSeesTheHeightBinsAsChannels) {
  torch::manual_seed(5);
  VtmNet net(TinyConv());
  std::vector<VoxelGrid> grids = {RandomGrid(1, 0.02), VoxelGrid{}, RandomGrid(3, 0.005)};
  std::vector<const VoxelGrid*> ptrs;
  for (auto& g : grids) ptrs.push_back(&g);
  SparseVoxels sparse = ToSparse(ptrs);
  sparse.hints = torch::randn({3, perception::kVtmHints});
  EXPECT_TRUE(torch::equal(SparseToDense(sparse), ToDense(ptrs)));
  torch::Tensor a = net->FirstLayerSparse(sparse);
  EXPECT_TRUE(torch::allclose(a, net->FirstLayerDense(ToDense(ptrs), sparse.hints), 1e-5, 1e-6));
  // the same layers applied by hand to the hand-laid image
  auto params = net->named_parameters();
  for (int b = 0; b < 3; ++b) {
    torch::Tensor h = HeightBinImage(grids[b]);
    for (const char* c : {"conv1", "conv2"}) {
      h = torch::relu(torch::conv2d(h, params[std::string(c) + ".weight"],
                                    params[std::string(c) + ".bias"], 2, 1));
    }
    torch::Tensor want = h.flatten(1).mm(params["conv_out.weight"].t()) + net->input_bias +
                         sparse.hints.slice(0, b, b + 1).mm(net->hint_weight);
    EXPECT_LT(((a[b] - want[0]).norm() / want.norm()).item<double>(), 1e-5) << b;
  }
}

TEST(VtmNet, SigmaIsAVarianceAboveTheFloor) {
  torch::manual_seed(2);
  VtmNet net(Tiny());
  VoxelGrid g = RandomGrid(5, 0.02);
  // blow up the output layer so that some pre-activations are very negative
  {
    torch::NoGradGuard ng;
    for (auto& p : net->parameters()) p.mul_(50.0);
  }
  VtmOutput out = net->Forward(ToSparse(g));
  EXPECT_GT(out.sigma.min().item<double>(), kSigmaFloor - 1e-6);
  EXPECT_LT(out.sigma.min().item<double>(), 0.06);
}

TEST(VtmLoss, MatchesTheCppNllAndItsMinOverLabelings) {
  const Points truth = testing::Scaled(testing::LiftedCorner());
  GaussianMesh e = testing::NoisyEstimate(ApplySymmetry(truth, 6), 0.02, 0.05, 0.5, 3);
  VtmOutput out;
  out.mu = torch::from_blob(e.mu.data(), {1, kVertices, 3}).clone();
  out.sigma = torch::from_blob(e.sigma.data(), {1, kVertices, 3}).clone();
  Points t = truth;
  torch::Tensor target = torch::from_blob(t.data(), {1, kVertices, 3}).clone();
  torch::Tensor all = LabelingNll(out, target);
  for (int k = 0; k < kSymmetries; ++k) {
    const double want = GaussianNll(ApplySymmetry(truth, k), e);
    EXPECT_NEAR(all[0][k].item<double>(), want, 1e-4 * std::abs(want)) << "k=" << k;
  }
  torch::Tensor best;
  const double m = MinLabelingNll(out, target, &best)[0].item<double>();
  int best_cpp = -1;
  EXPECT_NEAR(m, MinSymmetryNll(truth, e, &best_cpp), 1e-4 * std::abs(m));
  EXPECT_EQ(best[0].item<int64_t>(), best_cpp);
  EXPECT_EQ(best_cpp, 6);
  // by hand: mu = t, sigma = 1 everywhere gives 0 for labeling 0
  out.mu = target.clone();
  out.sigma = torch::ones_like(target);
  EXPECT_NEAR(MinLabelingNll(out, target)[0].item<double>(), 0.0, 1e-9);
}

// Both input layers: the dense one and the conv encoder (with hint inputs).
TEST(VtmModel, SavesAsFloat16AndLoadsBack) {
  torch::manual_seed(3);
  for (VtmConfig c : {Tiny(), TinyConv()}) {
    c.storage = "float16";
    VtmNet net(c);
    const std::string dir = TempDir("fp16");
    SaveVtmModel(dir, net, "synthetic", {{"epochs", 0}});
    VtmModel model = VtmModel::Load(dir);
    EXPECT_EQ(model.config().encoder, c.encoder);
    VoxelGrid g = RandomGrid(7, 0.02);
    perception::VtmHints hints{};
    hints[0] = 0.3f;
    torch::NoGradGuard ng;
    SparseVoxels v = ToSparse(g);
    v.hints = HintTensor({hints});
    GaussianMesh want = ToGaussianMesh(net->Forward(v), 0);
    GaussianMesh back = model.Predict(g, &hints);
    EXPECT_LT((back.mu - want.mu).cwiseAbs().maxCoeff(), 2e-2) << c.encoder;
    EXPECT_LT((back.sigma - want.sigma).cwiseAbs().maxCoeff(), 2e-2) << c.encoder;
    fs::remove_all(dir);
  }
}

TEST(VtmModel, BadModelFoldersAreInputErrors) {
  torch::manual_seed(4);
  const std::string dir = TempDir("bad");
  EXPECT_THROWS_MESSAGE(VtmModel::Load(dir), InputError, ": no such directory");  // missing
  VtmNet net(Tiny());
  SaveVtmModel(dir, net, "", {});
  EXPECT_NO_THROW(VtmModel::Load(dir));
  // a config that does not match the weights
  nlohmann::json j = nlohmann::json::parse(ReadFileBytes(dir + "/model.json"));
  j["config"]["hidden"] = {32, 8};
  AtomicWriteString(dir + "/model.json", j.dump());
  EXPECT_THROWS_MESSAGE(VtmModel::Load(dir), InputError, "more than model.pt's");
  // another kind of model
  j["config"]["hidden"] = {16, 8};
  j["kind"] = "predictor";
  AtomicWriteString(dir + "/model.json", j.dump());
  EXPECT_THROWS_MESSAGE(VtmModel::Load(dir), InputError, "is a 'predictor' model, expected 'vtm'");
  // truncated weights
  j["kind"] = "vtm";
  AtomicWriteString(dir + "/model.json", j.dump());
  std::string bytes = ReadFileBytes(dir + "/model.pt");
  AtomicWriteString(dir + "/model.pt", bytes.substr(0, bytes.size() / 3));
  EXPECT_THROWS_MESSAGE(VtmModel::Load(dir), InputError, "(truncated or replaced)");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace refold::estimate
