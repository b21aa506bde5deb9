#include "estimate/heading_sweep.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/metrics.h"

namespace refold::estimate {
namespace {

double RmsRadius(const Points& p) {
  const Eigen::RowVector2f c = p.leftCols<2>().colwise().mean();
  return std::sqrt((p.leftCols<2>().rowwise() - c).rowwise().squaredNorm().mean()) / kClothSide;
}

}  // namespace

perception::TrainingInputOptions EvaluationInputOptions(const Estimator& estimator) {
  perception::TrainingInputOptions in;
  in.camera_offset.setZero();
  in.mirror_probability = 0;
  in.rotation_max_deg = 0;
  in.tilt_max_deg = 0;
  in.z_shift_max = 0;
  in.canonical_heading = estimator.model().config().canonical_heading;
  in.heading_jitter_deg = 0;
  return in;
}

std::vector<HeadingSweepPoint> HeadingSweep(Estimator& estimator, const Points& mesh,
                                            double step_deg) {
  CheckGridMesh(mesh, "mesh");
  if (!(step_deg > 0 && step_deg <= 90)) throw std::invalid_argument("HeadingSweep: step_deg must be in (0, 90]");
  const perception::TrainingInputOptions in = EvaluationInputOptions(estimator);
  Eigen::RowVector3f centre = mesh.colwise().mean();
  centre.z() = 0;
  std::vector<HeadingSweepPoint> out;
  for (double deg = 0; deg < 90 - 1e-9; deg += step_deg) {
    Points turned =
        perception::RotateZ(mesh.rowwise() - centre, deg * M_PI / 180.0).rowwise() + centre;
    perception::TrainingInput input = perception::SynthesizeTrainingInput(turned, {}, 1, in);
    estimator.Reset();
    const perception::VtmHints hints = input.Hints({-1, -1});
    Estimate e = estimator.FromVoxels(input.voxels, input.frame, {}, input.heading, &hints);
    HeadingSweepPoint p;
    p.turn_deg = deg;
    p.mu_error = MinSymmetryVertexError(turned, e.MuWorld());
    p.mu_radius = RmsRadius(e.MuWorld());
    p.truth_radius = RmsRadius(turned);
    out.push_back(p);
  }
  return out;
}

double WorstOverMedian(const std::vector<HeadingSweepPoint>& sweep) {
  if (sweep.empty()) return 0;
  std::vector<double> e;
  for (const auto& p : sweep) e.push_back(p.mu_error);
  std::sort(e.begin(), e.end());
  const size_t n = e.size();
  const double median = n % 2 ? e[n / 2] : 0.5 * (e[n / 2 - 1] + e[n / 2]);
  return median > 0 ? e.back() / median : 0;
}

}  // namespace refold::estimate
