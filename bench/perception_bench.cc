// Perception micro-benchmarks: the per-frame path (segmentation, back-projection,
// voxelization) on a rendered 640x576 frame, and training-input synthesis (docs/perception.md).

#include <benchmark/benchmark.h>

#include <cmath>

#include "perception/bench.h"
#include "perception/rgbd_render.h"
#include "perception/segment.h"
#include "perception/training_input.h"
#include "perception/voxel_input.h"

namespace refold {
namespace {

struct Frame {
  perception::Camera cam = perception::DefaultCamera();
  Points mesh = perception::LiftedCornerCloth();
  std::vector<Eigen::Vector3d> grippers{mesh.row(VertexIndex(0, 31)).cast<double>().transpose()};
  perception::RgbdFrame f = perception::RenderRgbd(mesh, grippers, cam);
  cv::Mat prev = perception::SegmentCloth(f.color, f.depth, cam, perception::SegmentOptions{},
                                          cv::Mat(), grippers);
};

const Frame& TheFrame() {
  static const Frame f;
  return f;
}

void BM_SegmentTracked(benchmark::State& state) {
  const Frame& f = TheFrame();
  perception::SegmentOptions o;
  o.grabcut_scale = state.range(0) / 100.0;
  double iou = 0;
  for (auto _ : state) {
    cv::Mat m = perception::SegmentCloth(f.f.color, f.f.depth, f.cam, o, f.prev, f.grippers);
    iou = perception::MaskIoU(m, f.f.cloth_mask);
  }
  state.counters["iou"] = iou;
}
BENCHMARK(BM_SegmentTracked)->Arg(25)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond);

void BM_SegmentCold(benchmark::State& state) {
  const Frame& f = TheFrame();
  perception::SegmentOptions o;
  o.grabcut_scale = state.range(0) / 100.0;
  double iou = 0;
  for (auto _ : state) {
    cv::Mat m = perception::SegmentCloth(f.f.color, f.f.depth, f.cam, o, cv::Mat(), f.grippers);
    iou = perception::MaskIoU(m, f.f.cloth_mask);
  }
  state.counters["iou"] = iou;
}
BENCHMARK(BM_SegmentCold)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond);

void BM_BackProject(benchmark::State& state) {
  const Frame& f = TheFrame();
  for (auto _ : state) {
    Points p = perception::BackProjectMask(f.f.depth, f.prev, f.cam,
                                           perception::BackProjectOptions{}, f.grippers);
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_BackProject)->Unit(benchmark::kMicrosecond);

void BM_Voxelize(benchmark::State& state) {
  const Frame& f = TheFrame();
  Points p = perception::BackProjectMask(f.f.depth, f.prev, f.cam, perception::BackProjectOptions{},
                                         f.grippers);
  for (auto _ : state) {
    perception::VoxelInput v = perception::MakeVoxelInput(p);
    benchmark::DoNotOptimize(v.grid.data.data());
  }
  state.counters["points"] = static_cast<double>(p.rows());
}
BENCHMARK(BM_Voxelize)->Unit(benchmark::kMicrosecond);

void BM_RenderRgbd(benchmark::State& state) {
  const Frame& f = TheFrame();
  for (auto _ : state) {
    perception::RgbdFrame r = perception::RenderRgbd(f.mesh, f.grippers, f.cam);
    benchmark::DoNotOptimize(r.depth.data);
  }
}
BENCHMARK(BM_RenderRgbd)->Unit(benchmark::kMillisecond);

void BM_VisibleVertices(benchmark::State& state) {
  const Frame& f = TheFrame();
  for (auto _ : state) {
    auto v = perception::VisibleVertices(f.mesh, f.grippers, f.cam.Centre());
    benchmark::DoNotOptimize(v.data());
  }
}
BENCHMARK(BM_VisibleVertices)->Unit(benchmark::kMicrosecond);

void BM_SynthesizeTrainingInput(benchmark::State& state) {
  const Frame& f = TheFrame();
  uint64_t seed = 0;
  for (auto _ : state) {
    perception::TrainingInput t = perception::SynthesizeTrainingInput(f.mesh, f.grippers, seed++);
    benchmark::DoNotOptimize(t.voxels.data.data());
  }
  state.counters["samples_per_minute"] =
      benchmark::Counter(60.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SynthesizeTrainingInput)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace refold
