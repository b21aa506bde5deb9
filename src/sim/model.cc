#include "sim/model.h"

#include <cmath>
#include <stdexcept>

#include "core/enum_names.h"

namespace refold::sim {
namespace {

constexpr EnumNames<BendingModel, 2> kBendingModelNames = {
    {{BendingModel::kIsometric, "isometric"}, {BendingModel::kSprings, "springs"}}};

// Curvature at which bend-spring and plate energies agree: a 2 cm fold radius, typical of the
// soft folds of a small cloth under its own weight.
constexpr double kSpringRefCurvature = 1.0 / 0.02;

// Compliance (m/N) of a two-cell bend spring standing for bending stiffness B (N m) on spacing
// h: a distance spring of length L = 2h shortens by k^2 L^3 / 24 when bent to curvature k, and
// its energy stiffness/2 (k^2 L^3/24)^2 equals the plate energy B k^2 h^2 / 2 of its h^2 patch
// at k = kSpringRefCurvature when stiffness = 9 B / (k^2 h^4).
double BendSpringCompliance(double bending_stiffness, double h) {
  const double h2 = h * h;
  return kSpringRefCurvature * kSpringRefCurvature * h2 * h2 / (9.0 * bending_stiffness);
}

// Isometric bending on the flat grid, whose cotangent Laplacian (right triangles: weight 1 on
// the axis edges, 0 on the diagonals) is the 5-point stencil. Energy B/2 |Lx|^2 / A per vertex
// of area A, so the constraint C = Lx has compliance A / B. Interior vertices (area h^2) take
// the 5-point stencil; edge vertices (area h^2/2) the 3-point stencil along their edge, which
// bends the free edge and leaves the curvature across it to the row inside (a free edge
// carries no bending moment across it); corners none.
// Each set is ordered in colour batches whose stencils share no vertex: (i + 2j) mod 5 for the
// interior ones (two 5-point stencils overlap only within a grid distance of 2, and no two
// vertices that close have the same colour), the position along the edge mod 3 for the edge
// ones, one edge after another. Consecutive stencils then do not wait on each other's writes, and the batched
// Gauss-Seidel sweep converges further than the row-major one: 0.89-0.91 of the presets'
// bending lengths in the cantilever test against 0.87-0.89, at 0.7 of the time per sweep.
std::vector<BendStencilSet> IsometricStencils(double bending_stiffness, double yield_curvature,
                                              double h) {
  BendStencilSet interior, edge;
  interior.points = 5;
  interior.compliance = static_cast<float>(h * h / bending_stiffness);
  if (std::isfinite(yield_curvature)) interior.yield = static_cast<float>(yield_curvature * h * h);
  edge.points = 3;
  edge.compliance = static_cast<float>(h * h / 2 / bending_stiffness);
  const int last = kGrid - 1;
  for (int colour = 0; colour < 5; ++colour) {
    for (int i = 1; i < last; ++i) {
      for (int j = 1; j < last; ++j) {
        if ((i + 2 * j) % 5 != colour) continue;
        interior.v.insert(interior.v.end(),
                          {VertexIndex(i, j), VertexIndex(i - 1, j), VertexIndex(i + 1, j),
                           VertexIndex(i, j - 1), VertexIndex(i, j + 1)});
      }
    }
  }
  for (int colour = 0; colour < 3; ++colour) {
    for (int e : {0, last}) {  // the rows i = 0 and i = last, then the columns j = 0 and j = last
      for (int k = 1 + colour; k < last; k += 3) {
        edge.v.insert(edge.v.end(), {VertexIndex(e, k), VertexIndex(e, k - 1), VertexIndex(e, k + 1)});
      }
    }
    for (int e : {0, last}) {
      for (int k = 1 + colour; k < last; k += 3) {
        edge.v.insert(edge.v.end(), {VertexIndex(k, e), VertexIndex(k - 1, e), VertexIndex(k + 1, e)});
      }
    }
  }
  return {interior, edge};
}

void Require(bool ok, const char* field, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string("SimOptions.") + field + " must be " + rule);
}

// Greedy colouring of one spring kind: constraints are taken in index order and put into the
// first batch where neither vertex is used yet. On the grid this gives 2 batches per direction
// (4 per kind); projecting batch by batch is a red-black Gauss-Seidel sweep, whose convergence is
// as good as the natural order and whose batches are free of write conflicts.
ConstraintSet Coloured(const std::vector<Spring>& springs, SpringType type, double compliance,
                       int n) {
  std::vector<std::vector<int>> batches;
  std::vector<std::vector<char>> used;
  for (int s = 0; s < static_cast<int>(springs.size()); ++s) {
    const Spring& sp = springs[s];
    if (sp.type != type) continue;
    size_t k = 0;
    while (k < batches.size() && (used[k][sp.a] || used[k][sp.b])) ++k;
    if (k == batches.size()) {
      batches.emplace_back();
      used.emplace_back(n, 0);
    }
    batches[k].push_back(s);
    used[k][sp.a] = used[k][sp.b] = 1;
  }
  ConstraintSet set;
  set.compliance = static_cast<float>(compliance);
  for (const auto& batch : batches) {
    for (int s : batch) {
      set.a.push_back(springs[s].a);
      set.b.push_back(springs[s].b);
      set.rest.push_back(springs[s].rest);
    }
  }
  return set;
}

}  // namespace

BendingModel ParseBendingModel(const std::string& name) {
  return ParseEnum(kBendingModelNames, name, "bending model");
}

std::string BendingModelName(BendingModel model) { return EnumName(kBendingModelNames, model); }

void SimOptions::Validate() const {
  Require(substeps >= 1 && substeps <= 1000, "substeps", "in [1, 1000]");
  Require(stretch_iterations >= 1 && stretch_iterations <= 100, "stretch_iterations",
          "in [1, 100]");
  Require(bending == BendingModel::kIsometric || bending == BendingModel::kSprings, "bending",
          "isometric or springs");
  Require(bend_iterations >= 1 && bend_iterations <= 100, "bend_iterations", "in [1, 100]");
  Require(bend_over_relaxation >= 1 && bend_over_relaxation < 2, "bend_over_relaxation",
          "in [1, 2)");
  Require(frame_time > 0 && std::isfinite(frame_time), "frame_time", "finite and > 0 (s)");
  Require(gravity >= 0 && std::isfinite(gravity), "gravity", "finite and >= 0 (m/s^2)");
  Require(cloth_side > 0 && std::isfinite(cloth_side), "cloth_side", "finite and > 0 (m)");
  Require(thickness > 0 && std::isfinite(thickness), "thickness", "finite and > 0 (m)");
  Require(collision_margin > 0 && std::isfinite(collision_margin), "collision_margin",
          "finite and > 0 (m)");
  Require(std::isnan(table_friction) || (table_friction >= 0 && std::isfinite(table_friction)),
          "table_friction", "finite and >= 0 (or NaN for the material's value)");
  Require(std::isnan(cloth_friction) || (cloth_friction >= 0 && std::isfinite(cloth_friction)),
          "cloth_friction", "finite and >= 0 (or NaN for the material's value)");
  Require(static_friction_factor >= 1 && std::isfinite(static_friction_factor),
          "static_friction_factor", "finite and >= 1");
  Require(std::isfinite(tether_slack), "tether_slack", "finite (negative: no tethers)");
  Require(strain_limit >= 0 && strain_limit <= 10, "strain_limit", "in [0, 10] (0: off)");
  Require(max_speed > 0 && std::isfinite(max_speed), "max_speed", "finite and > 0 (m/s)");
}

double Model::TotalMass() const {
  double m = 0;
  for (float v : mass) m += v;
  return m;
}

Model BuildModel(const Material& material, const SimOptions& options) {
  material.Validate();
  options.Validate();
  Model model;
  model.material = material;
  model.options = options;
  model.n = kVertices;
  model.spacing = options.cloth_side / (kGrid - 1);
  model.dt = options.frame_time / options.substeps;
  model.rest = FlatCloth(options.cloth_side);

  // lumped masses: a third of each triangle's mass to each of its corners
  model.mass.assign(model.n, 0.0f);
  for (const auto& f : GridFaces()) {
    Eigen::Vector3f e1 = model.rest.row(f[1]) - model.rest.row(f[0]);
    Eigen::Vector3f e2 = model.rest.row(f[2]) - model.rest.row(f[0]);
    double area = 0.5 * e1.cross(e2).norm();
    for (int v : f) model.mass[v] += static_cast<float>(material.density * area / 3.0);
  }
  model.inv_mass.resize(model.n);
  for (int i = 0; i < model.n; ++i) model.inv_mass[i] = 1.0f / model.mass[i];

  std::vector<Spring> springs = GridSprings(model.rest);
  model.constraints.push_back(
      Coloured(springs, SpringType::kStretch, material.stretch_compliance, model.n));
  model.constraints.push_back(
      Coloured(springs, SpringType::kShear, material.shear_compliance, model.n));
  if (options.bending == BendingModel::kSprings) {
    model.constraints.push_back(Coloured(springs, SpringType::kBend,
                                         BendSpringCompliance(material.bending_stiffness,
                                                              model.spacing),
                                         model.n));
  } else {
    model.bend_stencils = IsometricStencils(material.bending_stiffness,
                                            material.bending_yield_curvature, model.spacing);
  }

  model.table_mu_k =
      std::isnan(options.table_friction) ? material.table_friction : options.table_friction;
  model.cloth_mu_k =
      std::isnan(options.cloth_friction) ? material.cloth_friction : options.cloth_friction;
  model.table_mu_s = options.static_friction_factor * model.table_mu_k;
  model.cloth_mu_s = options.static_friction_factor * model.cloth_mu_k;
  // stretch (h) and shear (h sqrt 2) neighbours are held apart by their own constraints
  model.collision_exclude = 1.5 * model.spacing;
  return model;
}

}  // namespace refold::sim
