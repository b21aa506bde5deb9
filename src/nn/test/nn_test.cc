#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"
#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "nn/checkpoint.h"
#include "nn/threading.h"
#include "nn/training.h"

namespace refold::nn {
namespace {
namespace fs = std::filesystem;

struct TinyImpl : torch::nn::Module {
  explicit TinyImpl(int hidden = 8) {
    fc1 = register_module("fc1", torch::nn::Linear(4, hidden));
    fc2 = register_module("fc2", torch::nn::Linear(hidden, 2));
    register_buffer("scale", torch::ones({2}));
  }
  torch::Tensor forward(torch::Tensor x) { return fc2(torch::tanh(fc1(x))); }
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
};
TORCH_MODULE(Tiny);

std::string TempDir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("refold_nn_test_" + name + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

TEST(Threading, PolicySetsOneThreadAndFindsOpenBlas) {
  ThreadingPlan p = ApplyThreadingPolicy();
  EXPECT_EQ(at::get_num_threads(), p.torch_threads);
  EXPECT_GE(p.blas_libraries, 1) << p.ToString();
}

TEST(Checkpoint, SaveLoadRoundTripGivesSameOutputs) {
  torch::manual_seed(1);
  Tiny a;
  auto x = torch::randn({3, 4});
  auto dir = TempDir("rt");
  ModelInfo info;
  info.kind = "tiny";
  info.config = {{"hidden", 8}};
  info.dataset_id = "synthetic";
  SaveModel(dir, *a, info);
  ModelInfo back = ReadModelInfo(dir, "tiny");
  EXPECT_EQ(back.config["hidden"], 8);
  EXPECT_EQ(back.dataset_id, "synthetic");
  torch::manual_seed(2);
  Tiny b;
  EXPECT_FALSE(torch::allclose(a->forward(x), b->forward(x)));
  LoadWeights(dir, *b);
  EXPECT_TRUE(torch::equal(a->forward(x), b->forward(x)));
  fs::remove_all(dir);
}

TEST(Checkpoint, TheSameWeightsSavedTwiceGiveTheSameBytes) {
  torch::manual_seed(1);
  Tiny a;
  auto dir = TempDir("bytes");
  SaveModuleArchive(dir + "/one.pt", *a);
  SaveModuleArchive(dir + "/two.pt", *a);
  EXPECT_EQ(ReadFileBytes(dir + "/one.pt"), ReadFileBytes(dir + "/two.pt"));
  Tiny b;
  LoadModuleArchive(dir + "/two.pt", *b);
  auto x = torch::randn({3, 4});
  EXPECT_TRUE(torch::equal(a->forward(x), b->forward(x)));
  fs::remove_all(dir);
}

TEST(Checkpoint, MissingTruncatedForeignAndMismatchedModelsAreInputErrors) {
  Tiny a;
  auto dir = TempDir("bad");
  EXPECT_THROWS_MESSAGE(ReadModelInfo(dir + "/nope"), InputError, "nope: no such directory");
  EXPECT_THROWS_MESSAGE(ReadModelInfo(dir), InputError, "model.json is missing");  // empty folder
  ModelInfo info;
  info.kind = "tiny";
  SaveModel(dir, *a, info);
  EXPECT_THROWS_MESSAGE(ReadModelInfo(dir, "predictor"), InputError,
                        "is a 'tiny' model, expected 'predictor'");  // wrong kind
  // config that does not match the weights
  Tiny wide(16);
  EXPECT_THROWS_MESSAGE(LoadWeights(dir, *wide), InputError,
                        "the config does not match the weights");
  // truncated archive: caught by the size check, and by LibTorch's reader without the sidecar
  std::string pt = dir + "/model.pt";
  std::string bytes = ReadFileBytes(pt);
  AtomicWriteString(pt, bytes.substr(0, bytes.size() / 2));
  EXPECT_THROWS_MESSAGE(ReadModelInfo(dir, "tiny"), InputError, "model.json records");
  EXPECT_THROWS_MESSAGE(LoadWeights(dir, *a), InputError, "not a readable LibTorch archive");
  // foreign file
  AtomicWriteString(pt, "this is not a torch archive\n");
  EXPECT_THROWS_MESSAGE(LoadWeights(dir, *a), InputError, "not a readable LibTorch archive");
  AtomicWriteString(dir + "/model.json", "{not json");
  EXPECT_THROWS_MESSAGE(ReadModelInfo(dir), InputError, "model.json: not valid JSON");
  fs::remove_all(dir);
}

TEST(Training, TinyNetLearnsAndResumesFromCheckpoint) {
  torch::manual_seed(3);
  Tiny net;
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(1e-2));
  auto x = torch::randn({64, 4});
  auto y = torch::stack({x.select(1, 0) * 0.5, x.select(1, 1) - x.select(1, 2)}, 1);
  auto step = [&](Tiny& n, torch::optim::Optimizer& o) {
    o.zero_grad();
    auto loss = torch::mse_loss(n->forward(x), y);
    loss.backward();
    o.step();
    return loss.item<double>();
  };
  double first = step(net, opt);
  for (int i = 0; i < 50; ++i) step(net, opt);
  double later = step(net, opt);
  EXPECT_LT(later, 0.5 * first);

  auto dir = TempDir("ckpt");
  TrainState st;
  st.epoch = 7;
  st.step = 52;
  st.stopping.Update(later, 7);
  SaveCheckpoint(dir, *net, opt, st);
  ASSERT_TRUE(HasCheckpoint(dir));
  Tiny net2;
  torch::optim::Adam opt2(net2->parameters(), torch::optim::AdamOptions(1e-2));
  TrainState back = LoadCheckpoint(dir, *net2, opt2);
  EXPECT_EQ(back.epoch, 7);
  EXPECT_EQ(back.step, 52);
  EXPECT_DOUBLE_EQ(back.stopping.best, later);
  // the resumed run continues exactly like the original one
  double a = step(net, opt), b = step(net2, opt2);
  EXPECT_DOUBLE_EQ(a, b);

  CsvLog log(dir + "/log.csv", {"epoch", "loss"});
  log.Row({1, 0.5});
  EXPECT_THROWS_MESSAGE(log.Row({1}), std::invalid_argument, "CsvLog::Row: 1 values for 2 columns");
  { CsvLog again(dir + "/log.csv", {"epoch", "loss"}); again.Row({2, 0.25}); }
  EXPECT_THROWS_MESSAGE(CsvLog(dir + "/log.csv", {"epoch", "other"}), InputError,
                        "existing log has columns 'epoch,loss', expected 'epoch,other'");
  std::ifstream in(dir + "/log.csv");
  std::string l1, l2, l3;
  std::getline(in, l1), std::getline(in, l2), std::getline(in, l3);
  EXPECT_EQ(l1, "epoch,loss");
  EXPECT_EQ(l3, "2,0.25");
  fs::remove_all(dir);
}

TEST(EarlyStopping, StopsAfterPatienceWithoutImprovement) {
  EarlyStopping e;
  e.patience = 2;
  EXPECT_TRUE(e.Update(1.0, 0));
  EXPECT_TRUE(e.Update(0.5, 1));
  EXPECT_FALSE(e.Update(0.6, 2));
  EXPECT_FALSE(e.ShouldStop());
  EXPECT_FALSE(e.Update(0.7, 3));
  EXPECT_TRUE(e.ShouldStop());
  EXPECT_EQ(e.best_epoch, 1);
}

}  // namespace
}  // namespace refold::nn
