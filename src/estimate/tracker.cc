#include "estimate/tracker.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/error.h"
#include "core/symmetry.h"

namespace refold::estimate {

void TrackerOptions::Validate() const {
  refine.Validate();
  if (!(restart_distance >= 0.0) || std::isnan(restart_distance))
    throw std::invalid_argument("TrackerOptions.restart_distance must be >= 0");
  if (!(gripper_weight >= 0.0) || !std::isfinite(gripper_weight))
    throw std::invalid_argument("TrackerOptions.gripper_weight must be finite and >= 0");
}

Tracker::Tracker(const TrackerOptions& options)
    : options_((options.Validate(), options)), refiner_(options.refine) {}

void Tracker::Reset(const std::optional<Points>& reference) {
  if (reference) CheckGridMesh(*reference, "tracker reference mesh");
  previous_world_ = reference;
  previous_is_reference_ = reference.has_value();
}

namespace {

double MeanDistance(const Points& a, const Points& b) {
  return (a - b).rowwise().norm().mean();
}

}  // namespace

int Tracker::ChooseSymmetry(const Points& mu, const Points* previous,
                            const std::vector<std::pair<int, Eigen::Vector3f>>& grippers) const {
  if (!options_.align || (previous == nullptr && grippers.empty())) return 0;
  int best_k = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kSymmetries; ++k) {
    const Permutation& perm = Symmetry(k);
    double cost = 0.0;
    if (previous) {
      for (int v = 0; v < kVertices; ++v) cost += (mu.row(perm[v]) - previous->row(v)).norm();
      cost /= kVertices;
    }
    if (!grippers.empty()) {
      double g = 0.0;
      for (const auto& [vertex, pos] : grippers) g += (mu.row(perm[vertex]) - pos.transpose()).norm();
      cost += options_.gripper_weight * g / grippers.size();
    }
    if (cost < best) {
      best = cost;
      best_k = k;
    }
  }
  return best_k;
}

Points Tracker::RigidFitXY(const Points& from, const Points& to) {
  const Eigen::RowVector2d cf = from.leftCols<2>().cast<double>().colwise().mean();
  const Eigen::RowVector2d ct = to.leftCols<2>().cast<double>().colwise().mean();
  double dot = 0.0, cross = 0.0;
  for (int v = 0; v < from.rows(); ++v) {
    const Eigen::RowVector2d a = from.row(v).head<2>().cast<double>() - cf;
    const Eigen::RowVector2d b = to.row(v).head<2>().cast<double>() - ct;
    dot += a.x() * b.x() + a.y() * b.y();
    cross += a.x() * b.y() - a.y() * b.x();
  }
  const double angle = std::atan2(cross, dot), c = std::cos(angle), s = std::sin(angle);
  Points out = from;
  for (int v = 0; v < from.rows(); ++v) {
    const double x = from(v, 0) - cf.x(), y = from(v, 1) - cf.y();
    out(v, 0) = static_cast<float>(c * x - s * y + ct.x());
    out(v, 1) = static_cast<float>(s * x + c * y + ct.y());
  }
  return out;
}

TrackResult Tracker::Update(const GaussianMesh& estimate, const NormFrame& frame,
                            const std::vector<GripperHint>& grippers) {
  estimate.Check("tracker estimate");
  std::vector<std::pair<int, Eigen::Vector3f>> hints;
  for (const GripperHint& h : grippers) {
    if (h.vertex < 0 || h.vertex >= kVertices)
      throw InputError("gripper hint: vertex index " + std::to_string(h.vertex) +
                       " is outside [0, 1024)");
    if (!h.position.allFinite()) throw InputError("gripper hint: position is not finite");
    const Eigen::Vector3d n{(h.position.x() - frame.centre.x()) * kNormScale,
                            (h.position.y() - frame.centre.y()) * kNormScale,
                            h.position.z() * kNormScale};
    hints.emplace_back(h.vertex, n.cast<float>());
  }
  TrackResult r;
  r.frame = frame;
  std::optional<Points> prev;
  if (previous_world_) prev = frame.ToNormalized(*previous_world_);
  r.symmetry = ChooseSymmetry(estimate.mu, prev ? &*prev : nullptr, hints);
  r.estimate.mu = ApplySymmetry(estimate.mu, r.symmetry);
  r.estimate.sigma = ApplySymmetry(estimate.sigma, r.symmetry);

  const double cloth_length = options_.refine.cloth_side * kNormScale;  // normalized units
  if (prev && options_.rigid_warm_start) prev = RigidFitXY(*prev, r.estimate.mu);
  if (prev) r.previous_distance = MeanDistance(*prev, r.estimate.mu) / cloth_length;
  r.warm_started = prev && !previous_is_reference_ && r.previous_distance <= options_.restart_distance;
  if (options_.refine_enabled) {
    r.mesh = r.warm_started ? *prev : r.estimate.mu;
    r.refine = refiner_.Refine(r.estimate, &r.mesh);
    if (r.warm_started && options_.cold_start_too) {
      Points cold = r.estimate.mu;
      RefineSummary c = refiner_.Refine(r.estimate, &cold);
      if (c.final_loss < r.refine.final_loss) {
        c.time_ms += r.refine.time_ms;
        r.mesh = std::move(cold), r.refine = c, r.cold_start_chosen = true;
      } else {
        r.refine.time_ms += c.time_ms;
      }
    }
  } else {
    r.mesh = r.estimate.mu;
    r.refine.message = "refinement disabled";
  }
  r.mesh_world = frame.ToWorld(r.mesh);
  previous_world_ = r.mesh_world;
  previous_is_reference_ = false;
  return r;
}

}  // namespace refold::estimate
