// Dataset generation speed (refold generate): one paper-configuration sequence, and a small
// dataset with --jobs 2 (frames/s, s/sequence, bytes/frame on disk). The estimate for the
// paper's 3691 sequences is (3691 / sequences) x the dataset time; docs/data-format.md and the
// README give the measured figures.
//
//   build/bench/data_bench        (about 2 minutes on the 2-core machine)

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "data/generate.h"

namespace refold {
namespace fs = std::filesystem;
namespace {

long DirBytes(const fs::path& dir) {
  long b = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) b += static_cast<long>(e.file_size());
  }
  return b;
}

// One sequence of 3 manipulations at the paper's settings (default material, speed, substeps).
void BM_GenerateSequence(benchmark::State& state) {
  data::GenerateOptions o;
  o.seed = 1;
  sim::Model model = data::GenerationModel(o);
  long frames = 0, manipulations = 0, motion = 0;
  int k = 0;
  for (auto _ : state) {
    data::GeneratedSequence g = data::GenerateSequence(model, o, k++);
    frames += g.stats.frames;
    manipulations += g.stats.manipulations;
    motion += g.stats.motion_frames;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["frames/seq"] = static_cast<double>(frames) / k;
  state.counters["motion_frames/manip"] = static_cast<double>(motion) / manipulations;
}
BENCHMARK(BM_GenerateSequence)->Unit(benchmark::kSecond)->Iterations(2)->UseRealTime();

// A small dataset, 2 jobs, written to disk.
void BM_GenerateJobs2(benchmark::State& state) {
  data::GenerateOptions o;
  o.sequences = static_cast<int>(state.range(0));
  o.seed = 2;
  o.sequences_per_part = 2;
  data::GenerateControl c;
  c.jobs = 2;
  fs::path dir = fs::temp_directory_path() / ("refold_data_bench_" + std::to_string(getpid()));
  data::GenerateSummary s;
  long bytes = 0;
  for (auto _ : state) {
    fs::remove_all(dir);
    s = data::Generate(o, dir.string(), c);
    bytes = DirBytes(dir);
  }
  fs::remove_all(dir);
  state.counters["frames/s"] = s.frames_written / s.wall_s;
  state.counters["s/seq"] = s.wall_s / s.sequences_written;
  state.counters["bytes/frame"] = static_cast<double>(bytes) / s.frames_written;
  state.counters["paper_3691_h"] = 3691 * s.wall_s / s.sequences_written / 3600.0;
  state.counters["paper_3691_GB"] = 3691.0 * bytes / s.sequences_written / 1e9;
}
BENCHMARK(BM_GenerateJobs2)->Arg(4)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace refold
