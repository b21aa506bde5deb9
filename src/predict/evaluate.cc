#include "predict/evaluate.h"

#include <algorithm>
#include <cmath>

#include "core/clock.h"
#include "core/error.h"

namespace refold::predict {
namespace {

double MeanDistanceSide(const torch::Tensor& a, const torch::Tensor& b) {
  // normalized units -> cloth-side units: / 1.4
  return (a - b).pow(2).sum(-1).sqrt().mean().item<double>() / 1.4;
}

torch::Tensor InputShape(const ManipulationExample& ex, int64_t i) {
  auto shape = torch::zeros({1, kVertices, kShapeChannels});
  shape[0].slice(1, 0, 3).copy_(ex.positions[i]);
  for (int h = 0; h < 2; ++h) {
    int64_t v = ex.grasped[i][h].item<int64_t>();
    if (v >= 0) shape[0][v][3 + h] = 1.0f;
  }
  return shape;
}

void Stats(std::vector<double> v, double* mean, double* sd, double* median) {
  *mean = *sd = *median = 0;
  if (v.empty()) return;
  double s = 0;
  for (double x : v) s += x;
  *mean = s / v.size();
  double q = 0;
  for (double x : v) q += (x - *mean) * (x - *mean);
  *sd = std::sqrt(q / v.size());
  std::sort(v.begin(), v.end());
  *median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

torch::Tensor KinematicPrediction(const ManipulationExample& ex, int64_t i, int64_t horizon) {
  auto p = ex.positions[i].clone();
  auto moved = ex.motions.slice(0, i, i + horizon).sum(0).reshape({2, 3});
  for (int h = 0; h < 2; ++h) {
    int64_t v = ex.grasped[i][h].item<int64_t>();
    if (v >= 0) p[v] += moved[h];
  }
  return p;
}

HorizonStats EvaluateHorizon(const Predictor& predictor,
                             const std::vector<ManipulationExample>& examples, int horizon,
                             uint64_t seed, double rotate_angle) {
  if (horizon < 1) throw std::invalid_argument("horizon must be >= 1");
  HorizonStats st;
  st.horizon = horizon;
  Rng rng(seed, static_cast<uint64_t>(horizon));
  std::vector<double> errors, times, still, kinematic;
  for (const auto& ex : examples) {
    const int64_t n = ex.steps();  // frames 0..n
    int64_t i = 0, h = horizon;
    if (n >= horizon) {
      i = static_cast<int64_t>(rng.Below(static_cast<uint64_t>(n - horizon + 1)));
    } else {
      h = n;  // shorter than the horizon: the whole example from frame 0
    }
    auto shape = InputShape(ex, i);
    auto motions = ex.motions.slice(0, i, i + h).reshape({1, h, 6});
    auto truth = ex.positions[i + h];
    if (rotate_angle != 0.0) {
      shape.slice(2, 0, 3).copy_(RotateZ(shape.slice(2, 0, 3), rotate_angle));
      motions = RotateZ(motions.reshape({1, h, 2, 3}), rotate_angle).reshape({1, h, 6});
    }
    Stopwatch t0;
    auto pred = predictor.Final(shape, motions);  // [1, 1024, 3]
    times.push_back(
        t0.Milliseconds());
    auto p = pred[0].to(torch::kFloat32);
    if (rotate_angle != 0.0) p = RotateZ(p, -rotate_angle);
    errors.push_back(MeanDistanceSide(p, truth));
    still.push_back(MeanDistanceSide(ex.positions[i], truth));
    kinematic.push_back(MeanDistanceSide(KinematicPrediction(ex, i, h), truth));
  }
  st.count = static_cast<int>(errors.size());
  Stats(errors, &st.mean, &st.stddev, &st.median);
  double sd_unused, median_unused;
  Stats(still, &st.still_mean, &sd_unused, &median_unused);
  Stats(kinematic, &st.kinematic_mean, &sd_unused, &median_unused);
  Stats(times, &st.time_ms, &sd_unused, &st.time_median_ms);
  return st;
}

std::vector<double> ErrorAlong(const Predictor& predictor, const ManipulationExample& example,
                               torch::Tensor* predicted) {
  const int64_t n = example.steps();
  auto pred = predictor.Rollout(InputShape(example, 0), example.motions.reshape({1, n, 6}))[0]
                  .to(torch::kFloat32);
  std::vector<double> e;
  for (int64_t f = 0; f < n; ++f) e.push_back(MeanDistanceSide(pred[f], example.positions[f + 1]));
  if (predicted) *predicted = pred;
  return e;
}

}  // namespace refold::predict
