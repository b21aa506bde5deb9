// Shape-transition predictor speed (docs/predictor.md): 100-frame final-shape prediction at
// batch 1 (Table III's 10.8 ms), and forward + backward through 200 frames at batch 1 and 32.
// The same cases as `refold bench predict`; both run under nn::ApplyThreadingPolicy().
#include <benchmark/benchmark.h>

#include "nn/threading.h"
#include "predict/predictor.h"

namespace refold::predict {
namespace {

PredictorConfig Config(int64_t preset) {
  if (preset == 2) return PredictorConfig::Vertex();
  return preset == 0 ? PredictorConfig::Compact() : PredictorConfig::Paper();
}

void BM_FinalShape(benchmark::State& state) {
  nn::ApplyThreadingPolicy();
  torch::manual_seed(0);
  Predictor p(Config(state.range(0)));
  p.net()->eval();
  auto shape = torch::randn({1, 1024, 5}) * 0.5;
  auto m = torch::randn({state.range(2), state.range(1), 6}) * 0.01;
  for (auto _ : state) benchmark::DoNotOptimize(p.Final(shape, m));
  state.SetLabel(p.config().preset);
}
// args: preset (0 compact, 1 paper, 2 vertex), frames, batch
BENCHMARK(BM_FinalShape)->Args({0, 100, 1})->Args({1, 100, 1})->Args({2, 100, 1})
    ->Args({0, 100, 32})->Args({1, 100, 32})->Args({2, 100, 32})->Unit(benchmark::kMillisecond);

void BM_Gradient(benchmark::State& state) {
  nn::ApplyThreadingPolicy();
  torch::manual_seed(0);
  Predictor p(Config(state.range(0)));
  p.net()->eval();
  auto shape = torch::randn({1, 1024, 5}) * 0.5;
  auto goal = torch::randn({1, 1024, 3}) * 0.5;
  auto m = torch::randn({state.range(2), state.range(1), 6}) * 0.01;
  auto loss = [&](const torch::Tensor& o, const torch::Tensor&) {
    return (o - goal).pow(2).mean({1, 2});
  };
  for (auto _ : state) benchmark::DoNotOptimize(p.FinalGradient(shape, m, loss).grad);
  state.SetLabel(p.config().preset);
}
BENCHMARK(BM_Gradient)->Args({0, 200, 1})->Args({0, 200, 32})->Args({2, 200, 1})->Args({2, 200, 32})->Args({1, 200, 1})
    ->Args({1, 200, 32})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace refold::predict
