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
