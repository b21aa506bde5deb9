// Estimation speed (docs/estimation.md): refinement (plain C++) and, when LibTorch is built, the
// VtM net's forward pass at batch 1. Reported, never asserted.

#include <benchmark/benchmark.h>

#include "estimate/refine.h"
#include "estimate/test/test_shapes.h"

namespace refold::estimate {
namespace {

// A cold refinement from mu: the truth is a folded cloth, mu carries i.i.d. noise of
// `noise` normalized units (range(0) / 1000) per coordinate, variances 0.05 + U(0, 0.3).
void BM_RefineFromMu(benchmark::State& state) {
  const double noise = state.range(0) / 1000.0;
  const GaussianMesh e =
      testing::NoisyEstimate(testing::Scaled(testing::FoldedCloth(0.0, 0.015)), noise, 0.05, 0.3, 1);
  Refiner refiner;
  double iterations = 0, n = 0;
  for (auto _ : state) {
    Points mesh = e.mu;
    RefineSummary s = refiner.Refine(e, &mesh);
    iterations += s.iterations;
    ++n;
    benchmark::DoNotOptimize(mesh.data());
  }
  state.counters["iterations"] = iterations / n;
}
BENCHMARK(BM_RefineFromMu)->Arg(5)->Arg(10)->Arg(30)->Unit(benchmark::kMillisecond);

// The full 300 iterations (stabilization rule off): the worst case.
void BM_Refine300(benchmark::State& state) {
  const GaussianMesh e =
      testing::NoisyEstimate(testing::Scaled(testing::FoldedCloth(0.0, 0.015)), 0.01, 0.05, 0.3, 1);
  RefineOptions o;
  o.window = 1000;
  Refiner refiner(o);
  for (auto _ : state) {
    Points mesh = e.mu;
    refiner.Refine(e, &mesh);
    benchmark::DoNotOptimize(mesh.data());
  }
}
BENCHMARK(BM_Refine300)->Unit(benchmark::kMillisecond);

// One loss + gradient evaluation by the fast kernel (includes loading the workspace).
void BM_RefineLossAndGradient(benchmark::State& state) {
  const GaussianMesh e =
      testing::NoisyEstimate(testing::Scaled(testing::FoldedCloth()), 0.01, 0.05, 0.3, 1);
  Refiner refiner;
  Points g;
  for (auto _ : state) {
    RefineLoss l = refiner.Loss(e, e.mu, &g);
    benchmark::DoNotOptimize(l.total);
  }
}
BENCHMARK(BM_RefineLossAndGradient)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace refold::estimate

#ifdef REFOLD_HAVE_VTM
#include "estimate/train.h"
#include "estimate/vtm.h"
#include "nn/threading.h"
#include "perception/training_input.h"
#include "perception/voxel_input.h"

namespace refold::estimate {
namespace {

VoxelGrid TypicalGrid() {
  // a folded cloth seen from the default camera, with noise: a typical occupied count
  return perception::SynthesizeTrainingInput(testing::FoldedCloth(0.0, 0.015), {}, 7,
                                             perception::TrainingInputOptions{})
      .voxels;
}

// VtM forward at batch 1, random weights: range(0) = 0 compact (sparse first layer), 1 paper,
// 2 conv.
void BM_VtmForwardBatch1(benchmark::State& state) {
  nn::ApplyThreadingPolicy();
  const VtmConfig configs[] = {VtmConfig::Compact(), VtmConfig::Paper(), VtmConfig::Conv()};
  VtmModel model(VtmNet(configs[state.range(0)]));
  const VoxelGrid g = TypicalGrid();
  for (auto _ : state) benchmark::DoNotOptimize(model.Predict(g).mu.data());
  state.counters["occupied"] = g.Occupied();
}
BENCHMARK(BM_VtmForwardBatch1)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// One training sample's input synthesis (occlusion, noise, augmentation, voxels).
void BM_SynthesizeTrainingInput(benchmark::State& state) {
  const Points mesh = testing::FoldedCloth(0.0, 0.015);
  uint64_t seed = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        perception::SynthesizeTrainingInput(mesh, {}, seed++, perception::TrainingInputOptions{}));
  }
}
BENCHMARK(BM_SynthesizeTrainingInput)->Unit(benchmark::kMillisecond);

// One SignSGD training step of the compact net at batch 32 (inputs prepared beforehand).
void BM_CompactTrainStep(benchmark::State& state) {
  nn::ApplyThreadingPolicy();
  std::vector<TruthFrame> frames(1);
  frames[0].mesh = testing::FoldedCloth(0.0, 0.015);
  MemoryFrames set(frames);
  std::vector<long> ids(32, 0);
  std::vector<uint64_t> seeds;
  for (int i = 0; i < 32; ++i) seeds.push_back(i + 1);
  const VtmBatch batch = MakeBatch(set, ids, seeds, perception::TrainingInputOptions{});
  VtmNet net(VtmConfig::Compact());
  for (auto _ : state) benchmark::DoNotOptimize(SignSgdStep(net, batch, 1e-5));
}
BENCHMARK(BM_CompactTrainStep)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace refold::estimate
#endif
