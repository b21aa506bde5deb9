#include "correct/scenario.h"

#include <cmath>
#include <stdexcept>

#include "core/enum_names.h"
#include "core/error.h"
#include "core/normalize.h"
#include "core/rng.h"

namespace refold::correct {

namespace {
constexpr EnumNames<Scenario, 3> kScenarioNames = {
    {{Scenario::kNone, "none"}, {Scenario::kSlip, "slip"}, {Scenario::kPush, "push"}}};
}  // namespace

Scenario ParseScenario(const std::string& name) {
  return ParseEnum(kScenarioNames, name, "scenario");
}

std::string ToString(Scenario s) { return EnumName(kScenarioNames, s); }

std::vector<Scenario> AllScenarios() { return {Scenario::kNone, Scenario::kSlip, Scenario::kPush}; }

void ScenarioOptions::Validate() const {
  if (!(slip_friction >= 0) || !std::isfinite(slip_friction)) {
    throw std::invalid_argument("ScenarioOptions.slip_friction must be finite and >= 0");
  }
  if (!std::isfinite(push_distance)) {
    throw std::invalid_argument("ScenarioOptions.push_distance must be finite");
  }
  if (push_from < 0) throw std::invalid_argument("ScenarioOptions.push_from must be >= 0");
}

Eigen::Vector2d Disturbance::TableMotion(int f) const {
  if (scenario != Scenario::kPush || f < push_from || f >= push_to) return Eigen::Vector2d::Zero();
  return push_total / (push_to - push_from);
}

Disturbance MakeDisturbance(Scenario scenario, const manip::Manipulation& m, int motion_frames,
                            const ScenarioOptions& options) {
  options.Validate();
  Disturbance d;
  d.scenario = scenario;
  if (scenario != Scenario::kPush) return d;
  Eigen::Vector2d dir = m.d.norm() > 1e-12 ? Eigen::Vector2d(m.d.normalized())
                                           : Eigen::Vector2d(1, 0);
  d.push_from = options.push_from;
  d.push_to = std::max(options.push_from + 1, motion_frames / 2);
  d.push_total = dir * options.push_distance;
  return d;
}

sim::Model ScenarioModel(Scenario scenario, const sim::Material& material,
                         const ScenarioOptions& options, const sim::SimOptions& sim) {
  options.Validate();
  sim::SimOptions o = sim;
  if (scenario == Scenario::kSlip) o.table_friction = options.slip_friction;
  return sim::BuildModel(material, o);
}

void Perturbation::Validate() const {
  if (!(translation >= 0) || !std::isfinite(translation)) {
    throw std::invalid_argument("Perturbation.translation must be finite and >= 0");
  }
  if (!(rotation_deg >= 0) || !std::isfinite(rotation_deg)) {
    throw std::invalid_argument("Perturbation.rotation_deg must be finite and >= 0");
  }
}

Points PerturbStart(const Points& mesh, const Perturbation& p, uint64_t seed, uint64_t stream) {
  p.Validate();
  CheckGridMesh(mesh, "start mesh");
  Rng rng(seed, stream);
  const double angle = rng.Normal(0, p.rotation_deg) * M_PI / 180.0;
  const double tx = rng.Normal(0, p.translation), ty = rng.Normal(0, p.translation);
  const Eigen::Vector2d c = XyBoxCentre(mesh);
  const double ca = std::cos(angle), sa = std::sin(angle);
  Points out = mesh;
  for (int v = 0; v < mesh.rows(); ++v) {
    const double x = mesh(v, 0) - c.x(), y = mesh(v, 1) - c.y();
    out(v, 0) = static_cast<float>(c.x() + ca * x - sa * y + tx);
    out(v, 1) = static_cast<float>(c.y() + sa * x + ca * y + ty);
  }
  return out;
}

}  // namespace refold::correct
