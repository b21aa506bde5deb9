// Core kernels: voxelization and metrics.
#include <benchmark/benchmark.h>

#include "core/metrics.h"
#include "core/rng.h"
#include "core/voxel.h"

namespace refold {

static void BM_Voxelize20kPoints(benchmark::State& state) {
  Rng rng(1);
  Points p(20000, 3);
  for (int r = 0; r < p.rows(); ++r)
    p.row(r) << rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0, 0.5);
  for (auto _ : state) benchmark::DoNotOptimize(Voxelize(p));
}
BENCHMARK(BM_Voxelize20kPoints);

static void BM_XyIou(benchmark::State& state) {
  Points a = FlatCloth(), b = FlatCloth();
  b.col(0).array() += 0.05f;
  for (auto _ : state) benchmark::DoNotOptimize(XyIou(a, b));
}
BENCHMARK(BM_XyIou);

}  // namespace refold
