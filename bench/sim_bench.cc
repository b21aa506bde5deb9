// Simulator micro-benchmarks: one frame of the resting cloth, of the half fold's middle, and the
// collision candidate search (flat and folded). Speeds are reported, never asserted.

#include <benchmark/benchmark.h>

#include "sim/collision.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold {
namespace {

const std::array<Eigen::Vector3d, 2> kStill = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};

void BM_StepFrameFlat(benchmark::State& st) {
  sim::SimOptions o;
  o.self_collision = st.range(0) != 0;
  sim::Model m = sim::BuildModel(sim::Material{}, o);
  sim::State s = sim::StateFromMesh(m, FlatCloth());
  for (auto _ : st) sim::StepFrame(m, &s, kStill);
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_StepFrameFlat)->Arg(0)->Arg(1);

// The folded state halfway through -1 -1 -1 1 1.4 0: two layers in contact, both hands holding.
void BM_StepFrameFolding(benchmark::State& st) {
  sim::Model m = sim::BuildModel();
  sim::State s = sim::StateFromMesh(m, FlatCloth());
  manip::Trajectory t =
      manip::PlanTrajectory(manip::Manipulation::Parse("-1 -1 -1 1 1.4 0"), FlatCloth());
  for (int h = 0; h < 2; ++h) sim::Grasp(m, &s, h, t.grasp_vertex[h]);
  const int half = (3 * t.motion_frames) / 4;
  for (int f = 0; f < half; ++f) sim::StepFrame(m, &s, t.motions[f]);
  std::array<Eigen::Vector3d, 2> tiny = {Eigen::Vector3d(1e-5, 0, 0), Eigen::Vector3d(1e-5, 0, 0)};
  for (auto _ : st) {
    sim::State copy = s;
    sim::StepFrame(m, &copy, tiny);
    benchmark::DoNotOptimize(copy.x.data());
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_StepFrameFolding);

void BM_HalfFoldManipulation(benchmark::State& st) {
  sim::Model m = sim::BuildModel();
  manip::Manipulation man = manip::Manipulation::Parse("-1 -1 -1 1 1.4 0");
  int frames = 0;
  for (auto _ : st) {
    sim::State s = sim::StateFromMesh(m, FlatCloth());
    Sequence seq;
    sim::RunManipulation(m, man, sim::RunOptions{}, &s, &seq);
    frames += seq.frames() - 1;
  }
  st.SetItemsProcessed(frames);  // items/s = frames per second
}
BENCHMARK(BM_HalfFoldManipulation)->Unit(benchmark::kMillisecond);

void BM_FindCollisionPairs(benchmark::State& st) {
  sim::Model m = sim::BuildModel();
  Points p = FlatCloth();
  sim::State s = sim::StateFromMesh(m, p);
  sim::HashGrid grid;
  sim::CollisionPairs pairs;
  for (auto _ : st) {
    sim::FindCollisionPairs(m, s.x.data(), s.y.data(), s.z.data(), 0.012f, &grid, &pairs);
    benchmark::DoNotOptimize(pairs.a.data());
  }
}
BENCHMARK(BM_FindCollisionPairs);

// The same on the settled half fold: two layers, a few hundred pairs (what the steps see).
void BM_FindCollisionPairsFolded(benchmark::State& st) {
  sim::Model m = sim::BuildModel();
  sim::State s = sim::StateFromMesh(m, FlatCloth());
  sim::RunManipulation(m, manip::Manipulation::Parse("-1 -1 -1 1 1.4 0"), sim::RunOptions{}, &s,
                       nullptr);
  sim::HashGrid grid;
  sim::CollisionPairs pairs;
  for (auto _ : st) {
    sim::FindCollisionPairs(m, s.x.data(), s.y.data(), s.z.data(), 0.012f, &grid, &pairs);
    benchmark::DoNotOptimize(pairs.a.data());
  }
  st.counters["pairs"] = pairs.size();
}
BENCHMARK(BM_FindCollisionPairsFolded);

}  // namespace
}  // namespace refold
