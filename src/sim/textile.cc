#include "sim/textile.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/metrics.h"
#include "sim/state.h"
#include "sim/step.h"

namespace refold::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Height of the test scenes: far above the table (z = 0), so nothing touches it.
constexpr float kSceneHeight = 0.5f;
constexpr double kDroopDeg = 41.5;  // ASTM D1388's inclined plane

const std::array<Eigen::Vector3d, 2> kStill = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};

// The model with a settling drag and the listed vertices pinned (inverse mass 0).
Model PinnedModel(Material material, const SimOptions& options, const SettleOptions& settle,
                  const std::vector<int>& pinned) {
  settle.Validate();
  material.damping = settle.damping;
  Model model = BuildModel(material, options);
  for (int v : pinned) model.inv_mass[v] = 0.0f;
  return model;
}

double MaxSpeed(const State& s) {
  double m2 = 0;
  for (size_t i = 0; i < s.x.size(); ++i) {
    m2 = std::max(m2, double(s.vx[i]) * s.vx[i] + double(s.vy[i]) * s.vy[i] +
                          double(s.vz[i]) * s.vz[i]);
  }
  return std::sqrt(m2);
}

State Settle(const Model& model, Points start, const SettleOptions& settle) {
  State s = StateFromMesh(model, start);
  for (int f = 0; f < settle.frames; ++f) StepFrame(model, &s, kStill);
  return s;
}

}  // namespace

double BendingLength(const Material& material, double gravity) {
  return std::cbrt(material.bending_stiffness / (material.density * gravity));
}

void SettleOptions::Validate() const {
  if (frames < 1 || frames > 100000) {
    throw std::invalid_argument("SettleOptions.frames must be in [1, 100000]");
  }
  if (!(damping >= 0) || !std::isfinite(damping)) {
    throw std::invalid_argument("SettleOptions.damping must be finite and >= 0");
  }
}

CantileverResult Cantilever(const Material& material, const SimOptions& options,
                            const SettleOptions& settle) {
  CantileverResult r;
  r.expected_bending_length_m = BendingLength(material, options.gravity);
  const double h = options.cloth_side / (kGrid - 1);
  Points start = FlatCloth(options.cloth_side);
  start.col(2).setConstant(kSceneHeight);
  // Overhang k spacings: rows i <= 31 - k are clamped; the droop is read on the last row.
  r.overhang_at_41_5_m = std::nan("");
  for (int k = 1; k < kGrid - 1; ++k) {
    const int edge_row = kGrid - 1 - k;
    std::vector<int> pinned;
    for (int i = 0; i <= edge_row; ++i) {
      for (int j = 0; j < kGrid; ++j) pinned.push_back(VertexIndex(i, j));
    }
    Model model = PinnedModel(material, options, settle, pinned);
    State s = Settle(model, start, settle);
    double droop = 0;
    for (int j = 0; j < kGrid; ++j) {
      int edge = VertexIndex(edge_row, j), tip = VertexIndex(kGrid - 1, j);
      double dx = s.x[tip] - s.x[edge], dz = s.z[edge] - s.z[tip];
      droop += std::atan2(dz, dx) * 180.0 / kPi / kGrid;
    }
    r.overhang_m.push_back(k * h);
    r.droop_deg.push_back(droop);
    r.max_speed = MaxSpeed(s);
    const size_t n = r.droop_deg.size();
    if (n >= 2 && r.droop_deg[n - 2] < kDroopDeg && droop >= kDroopDeg) {
      double t = (kDroopDeg - r.droop_deg[n - 2]) / (droop - r.droop_deg[n - 2]);
      r.overhang_at_41_5_m = r.overhang_m[n - 2] + t * h;
      break;
    }
    if (n == 1 && droop >= kDroopDeg) {  // already past 41.5 deg at one spacing
      r.overhang_at_41_5_m = h * kDroopDeg / droop;
      break;
    }
  }
  r.bending_length_m = r.overhang_at_41_5_m / 2.0;
  return r;
}

DrapeResult Drape(const Material& material, const SimOptions& options,
                  const SettleOptions& settle) {
  DrapeResult r;
  r.disc_radius_m = 0.3 * options.cloth_side;
  Points start = FlatCloth(options.cloth_side);
  start.col(2).setConstant(kSceneHeight);
  std::vector<int> pinned;
  for (int v = 0; v < kVertices; ++v) {
    if (std::hypot(start(v, 0), start(v, 1)) <= r.disc_radius_m) pinned.push_back(v);
  }
  Model model = PinnedModel(material, options, settle, pinned);
  State s = Settle(model, start, settle);
  r.max_speed = MaxSpeed(s);
  r.projected_area_m2 = XyArea(s.Positions(), 0.0005);
  const double disc = kPi * r.disc_radius_m * r.disc_radius_m;
  const double cloth = options.cloth_side * options.cloth_side;
  r.drape_coefficient = (r.projected_area_m2 - disc) / (cloth - disc);
  return r;
}

StretchResult HangingStrip(const Material& material, const SimOptions& options, double load_n,
                           const SettleOptions& settle) {
  if (!(load_n >= 0) || !std::isfinite(load_n)) {
    throw std::invalid_argument("load must be finite and >= 0 (N)");
  }
  StretchResult r;
  r.load_n = load_n;
  // The cloth hangs in the x-z plane: row i at height kSceneHeight + side/2 - i h.
  const double side = options.cloth_side, h = side / (kGrid - 1);
  Points start = FlatCloth(side);
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      int v = VertexIndex(i, j);
      start(v, 0) = static_cast<float>(-side / 2 + j * h);
      start(v, 1) = 0.0f;
      start(v, 2) = static_cast<float>(kSceneHeight + side / 2 - i * h);
    }
  }
  std::vector<int> top;
  for (int j = 0; j < kGrid; ++j) top.push_back(VertexIndex(0, j));
  Model model = PinnedModel(material, options, settle, top);
  // the load as extra mass on the bottom row
  const double extra = load_n / options.gravity / kGrid;
  for (int j = 0; j < kGrid; ++j) {
    int v = VertexIndex(kGrid - 1, j);
    model.mass[v] += static_cast<float>(extra);
    model.inv_mass[v] = 1.0f / model.mass[v];
  }
  State s = Settle(model, start, settle);
  r.max_speed = MaxSpeed(s);
  double drop = 0;
  for (int j = 0; j < kGrid; ++j) {
    drop += (s.z[VertexIndex(0, j)] - s.z[VertexIndex(kGrid - 1, j)]) / kGrid;
  }
  r.strain = drop / side - 1.0;
  const double young = 1.0 / material.stretch_compliance;
  const double own_weight = material.density * side * side * options.gravity;
  r.expected_strain = (load_n + own_weight / 2) / (young * side);
  return r;
}

}  // namespace refold::sim
