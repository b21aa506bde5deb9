#include "predict/bench.h"

#include <algorithm>
#include <functional>

#include "core/clock.h"
#include "predict/predictor.h"

namespace refold::predict {
namespace {

BenchResult Time(const std::string& preset, const std::string& name, int frames, int batch,
                 int reps, const std::function<void()>& f) {
  f();  // warm-up
  std::vector<double> ms;
  for (int r = 0; r < reps; ++r) {
    Stopwatch t0;
    f();
    ms.push_back(
        t0.Milliseconds());
  }
  std::sort(ms.begin(), ms.end());
  BenchResult r;
  r.preset = preset;
  r.name = name;
  r.frames = frames;
  r.batch = batch;
  r.reps = reps;
  r.min_ms = ms.front();
  r.median_ms = ms[ms.size() / 2];
  return r;
}

}  // namespace

std::vector<BenchResult> BenchPredictor(const PredictorConfig& config, int reps) {
  torch::manual_seed(0);
  Predictor p(config);
  return BenchPredictor(p, config.preset, reps);
}

std::vector<BenchResult> BenchPredictor(Predictor& p, const std::string& label, int reps) {
  torch::manual_seed(0);
  p.net()->eval();
  std::vector<BenchResult> out;
  auto shape1 = torch::randn({1, 1024, 5}) * 0.5;
  for (int frames : {50, 100, 200}) {
    auto m = torch::randn({1, frames, 6}) * 0.01;
    out.push_back(Time(label, "final" + std::to_string(frames) + "_b1", frames, 1, reps,
                       [&] { p.Final(shape1, m); }));
  }
  auto m32 = torch::randn({32, 100, 6}) * 0.01;
  out.push_back(Time(label, "final100_b32", 100, 32, reps, [&] { p.Final(shape1, m32); }));
  auto goal = torch::randn({1, 1024, 3}) * 0.5;
  auto loss = [&](const torch::Tensor& o, const torch::Tensor&) {
    return (o - goal).pow(2).mean({1, 2});
  };
  for (int batch : {1, 32}) {
    auto m = torch::randn({batch, 200, 6}) * 0.01;
    out.push_back(Time(label, "grad200_b" + std::to_string(batch), 200, batch, reps,
                       [&] { p.FinalGradient(shape1, m, loss); }));
  }
  return out;
}

nlohmann::json ToJson(const std::vector<BenchResult>& results) {
  auto j = nlohmann::json::array();
  for (const auto& r : results) {
    j.push_back({{"preset", r.preset}, {"name", r.name}, {"frames", r.frames},
                 {"batch", r.batch}, {"median_ms", r.median_ms}, {"min_ms", r.min_ms},
                 {"reps", r.reps}});
  }
  return j;
}

}  // namespace refold::predict
