#pragma once
// The immutable half of the simulator (MuJoCo style): material, options, topology, rest state,
// masses and the constraint list in projection order. Mutable positions and velocities live in
// State (sim/state.h); step functions take (const Model&, State*), so states copy cheaply and
// rollouts can run side by side on one model. docs/simulator.md explains the method,
// docs/materials.md how each preset's numbers were chosen.

#include <Eigen/Dense>
#include <limits>
#include <string>
#include <vector>

#include "core/grid.h"
#include "core/springs.h"

namespace refold::sim {

/// A cloth material. Stretch and shear are XPBD compliances (inverse stiffness) of the grid
/// springs of core/springs.h, in m/N: a spring with compliance a pulls with (length - rest) / a
/// newtons. Bending is the physical plate stiffness; BuildModel turns it into the compliance of
/// the bending model that SimOptions::bending picks.
struct Material {
  std::string name = "default";
  // In-class defaults are the `default` preset (cotton hand towel; docs/materials.md).
  double density = 0.30;               ///< areal density, kg/m^2
  double stretch_compliance = 1e-3;    ///< orthogonal neighbours, m/N (1 / 2D Young's modulus)
  double shear_compliance = 1e-2;      ///< diagonal neighbours, m/N
  double bending_stiffness = 30e-6;    ///< plate bending stiffness B, N m (moment per curvature per width)
  /// Curvature (1/m) beyond which isometric bending turns plastic: the crease keeps what is bent
  /// past it (docs/simulator.md, "Bending"). Infinity: elastic. Springs ignore it.
  double bending_yield_curvature = 100.0;
  double damping = 0.5;                ///< linear drag on velocity, 1/s (air and internal)
  double table_friction = 0.3;         ///< cloth-table Coulomb coefficient (ARCSim default)
  double cloth_friction = 0.6;         ///< cloth-cloth Coulomb coefficient (ARCSim default)

  /// `default` (cotton hand towel), `tshirt`, `sweater`, `swimsuit`. Throws InputError listing
  /// the known names for any other name.
  static Material Named(const std::string& name);
  /// The names Named() accepts.
  static std::vector<std::string> Names();
  /// Throws std::invalid_argument naming the field unless every value is finite and in range.
  void Validate() const;
};

/// How the simulator resists bending (docs/simulator.md, "Bending").
enum class BendingModel {
  /// Isometric bending (Bergou et al. 2006; Wardetzky et al. 2007): one XPBD constraint per
  /// vertex on its cotangent Laplacian, energy B/2 (mean curvature x 2)^2 per area, quadratic in
  /// the positions; carries B into the shape (the cantilever test of sim/textile.h).
  kIsometric,
  /// Distance springs across two cells: energy grows like curvature^4, matched to B at a 2 cm
  /// fold radius only.
  kSprings,
};
/// "isometric", "springs".
BendingModel ParseBendingModel(const std::string& name);
std::string BendingModelName(BendingModel model);

/// Numerical and scene options. Defaults pass the physics tests of src/sim/test at the speed
/// target (docs/simulator.md).
struct SimOptions {
  int substeps = 10;              ///< XPBD substeps per 0.04 s frame (one iteration each)
  /// Sweeps over the stretch and shear constraints per substep (bend gets one). Two halve the
  /// strain of a cloth hanging from its corners (10 % -> 5 %) for ~25 % more time.
  int stretch_iterations = 2;
  /// Bending constraints. Isometric bending carries B into the cantilever test (0.92-0.93 of
  /// the bending lengths; springs 0.22-0.28) at 87 % of the springs' speed; the datasets and
  /// committed nets are made with it (docs/simulator.md, "Bending").
  BendingModel bending = BendingModel::kIsometric;
  /// Sweeps over the isometric bending constraints per substep (their multipliers accumulate);
  /// each adds ~15 % to a frame.
  int bend_iterations = 4;
  /// Over-relaxation of the isometric bending sweeps, in [1, 2): at 10 substeps and 4 sweeps
  /// 1 / 1.4 / 1.5 / 1.6 carry 0.74-0.82 / 0.86-0.89 / 0.89-0.91 / 0.92-0.93 of the presets'
  /// bending lengths into the cantilever test (docs/materials.md); a plate 300 times stiffer
  /// than the towel settles to 0.3 mm/s in 8 s at 1.6.
  double bend_over_relaxation = 1.6;
  double frame_time = kFrameTime; ///< seconds per frame
  double gravity = 9.81;          ///< m/s^2, along -z
  double cloth_side = kClothSide; ///< side of the square cloth at rest, m
  /// Cloth-cloth collision distance, m: vertices of different layers are kept this far apart.
  /// Above spacing/sqrt(2) (5.5 mm on the default cloth) so a vertex cannot slip through the
  /// middle of a grid cell of another layer; about two layers of a hand towel.
  double thickness = 0.008;
  bool self_collision = true;     ///< cloth-cloth contact on/off
  /// Extra search distance of the collision candidate list, m. Candidates are found once per
  /// frame and again mid-frame only when some vertex has moved more than half of this.
  double collision_margin = 0.004;
  /// Cloth-table friction coefficient (kinetic), >= 0; NaN = the material's value.
  double table_friction = std::numeric_limits<double>::quiet_NaN();
  /// Cloth-cloth friction coefficient (kinetic), >= 0; NaN = the material's value.
  double cloth_friction = std::numeric_limits<double>::quiet_NaN();
  /// Static coefficient = this factor times the kinetic one (1 = ARCSim's single coefficient).
  double static_friction_factor = 1.0;
  /// Tethers (long-range attachments) from every vertex to each held vertex allow this much
  /// strain beyond the rest distance; negative turns them off. 0: a vertex is never farther
  /// from a gripper than at rest, which holds a cloth hanging from two corners under 2 % strain
  /// (1 % slack lets the top row sag onto an ellipse and stretch 3.6 %, docs/simulator.md).
  double tether_slack = 0.0;
  /// Strain limiting (Provot 1995), our addition: after the constraint sweeps of each substep, a
  /// stretch or shear edge longer than (1 + strain_limit) times its rest length is shortened
  /// to it, split by inverse mass; 0 turns it off. The few Gauss-Seidel sweeps leave single
  /// edges at 50-160 % strain where the contacts and the bending push against them
  /// (docs/simulator.md, "Strain limiting").
  double strain_limit = 0.0;
  /// A vertex faster than this (m/s) means the simulation diverged (ComputeError).
  double max_speed = 20.0;

  /// Throws std::invalid_argument naming the field and the rule.
  void Validate() const;
};

/// Constraint list of one kind of spring, in projection order.
struct ConstraintSet {
  std::vector<int> a, b;          ///< vertex indices
  std::vector<float> rest;        ///< rest lengths, m
  float compliance = 0;           ///< m/N
  int size() const { return static_cast<int>(a.size()); }
};

/// Isometric bending constraints of one stencil shape: C = sum of the neighbours - (points - 1)
/// times the centre (the cotangent Laplacian of the flat grid), a 3-vector with rest value 0
/// (sim/constraints.h, ProjectBendStencil).
struct BendStencilSet {
  /// Vertices per stencil: 5 (interior: centre, (i-1, j), (i+1, j), (i, j-1), (i, j+1)) or 3
  /// (along an edge: the centre and its two neighbours on the edge).
  int points = 0;
  std::vector<int> v;             ///< size() * points vertex indices, the centre first
  float compliance = 0;           ///< vertex area / B, m/N
  /// Plastic yield of n . L: Material::bending_yield_curvature times h^2 for the interior
  /// stencils, infinity (elastic) for the edge ones, whose normal the stencil does not give.
  float yield = std::numeric_limits<float>::infinity();
  int size() const { return points == 0 ? 0 : static_cast<int>(v.size()) / points; }
};

/// Everything that does not change while simulating. Build with BuildModel; treat as immutable.
struct Model {
  Material material;
  SimOptions options;
  int n = 0;                      ///< vertex count (kVertices)
  double spacing = 0;             ///< rest distance of orthogonal neighbours, m
  double dt = 0;                  ///< substep length, s
  Points rest;                    ///< rest (flat) positions, n x 3, m
  std::vector<float> mass;        ///< per vertex, kg (lumped from triangle areas)
  /// 1 / mass; 0 pins a vertex in place (the textile tests' clamps, sim/textile.h).
  std::vector<float> inv_mass;
  /// Stretch, shear and (with BendingModel::kSprings) bend springs, each ordered in colour
  /// batches (no two constraints of a batch share a vertex), projected in this order every
  /// substep.
  std::vector<ConstraintSet> constraints;
  /// With BendingModel::kIsometric: the interior (5-point) and edge (3-point) stencils.
  std::vector<BendStencilSet> bend_stencils;
  double table_mu_k = 0, table_mu_s = 0;  ///< resolved cloth-table coefficients
  double cloth_mu_k = 0, cloth_mu_s = 0;  ///< resolved cloth-cloth coefficients
  /// Collision pairs closer than this at rest are skipped (their stretch/shear constraint
  /// keeps them apart), m.
  double collision_exclude = 0;

  /// The rest distance between two vertices (geodesic on the flat cloth), m.
  double RestDistance(int i, int j) const { return (rest.row(i) - rest.row(j)).norm(); }
  double TotalMass() const;
  /// Isometric bending stencils over all sets (0 with BendingModel::kSprings).
  int BendStencilCount() const {
    int n = 0;
    for (const auto& set : bend_stencils) n += set.size();
    return n;
  }
};

/// Builds the 32x32 cloth model. Validates both arguments (std::invalid_argument).
Model BuildModel(const Material& material = Material{}, const SimOptions& options = SimOptions{});

}  // namespace refold::sim
