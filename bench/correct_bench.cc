// Speed of one trajectory correction (docs/correction.md): Adam (one batch-1 rollout + backward
// per iteration) against CEM (population candidates per batched forward rollout), with the
// compact predictor (random weights: speed does not depend on them) on a remaining trajectory of
// `free` motion frames + 40 settle frames. Reported, never asserted.

#include <benchmark/benchmark.h>

#include "correct/optimize.h"
#include "nn/threading.h"
#include "predict/config.h"

namespace refold::correct {
namespace {

TrajectoryProblem Problem(const predict::Predictor& p, int free) {
  TrajectoryProblem pr;
  Points flat = FlatCloth();
  flat *= static_cast<float>(kNormScale);
  pr.shape = predict::ShapeInput(flat, {VertexIndex(31, 0), VertexIndex(31, 31)});
  pr.motions = torch::zeros({1, free + 40, 6});
  using torch::indexing::Slice;
  pr.motions.index({0, Slice(0, free), 0}).fill_(-0.008);
  pr.motions.index({0, Slice(0, free), 3}).fill_(-0.008);
  pr.goal = torch::zeros({kVertices, 3});
  pr.free_frames = free;
  pr.hand_active = {true, true};
  return pr;
}

const predict::Predictor& Compact() {
  static predict::Predictor* p = [] {
    nn::ApplyThreadingPolicy();
    torch::manual_seed(0);
    return new predict::Predictor(predict::PredictorConfig::Compact());
  }();
  return *p;
}

void BM_Correction(benchmark::State& state, Method method) {
  const auto& p = Compact();
  OptimizerOptions o;
  o.method = method;
  o.loss_threshold = 1e-12;  // run every iteration
  for (auto _ : state) {
    TrajectoryProblem pr = Problem(p, static_cast<int>(state.range(0)));
    CorrectionSummary s = OptimizeTrajectory(p, &pr, o);
    benchmark::DoNotOptimize(s.final_loss);
    state.counters["rollouts"] = s.rollouts;
  }
}

void BM_Rollout(benchmark::State& state) {
  const auto& p = Compact();
  TrajectoryProblem pr = Problem(p, 100);
  auto m = pr.motions.expand({state.range(0), pr.motions.size(1), 6}).contiguous();
  for (auto _ : state) benchmark::DoNotOptimize(p.Final(pr.shape, m));
}

BENCHMARK_CAPTURE(BM_Correction, adam, Method::kAdam)->Arg(50)->Arg(100)->Arg(160)
    ->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_Correction, cem, Method::kCem)->Arg(50)->Arg(100)->Arg(160)
    ->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_Rollout)->Arg(1)->Arg(16)->Arg(48)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace refold::correct
