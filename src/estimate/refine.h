#pragma once
// Mesh refinement (paper §IV-B): turns the VtM net's probabilistic estimate into one plausible
// mesh by sign-gradient descent on
//
//   loss(s) = sum 1/2 (s - mu)^2 / sigma                       (NLL, constant ln-sigma term dropped)
//           + spring_weight * sum_springs (|s_a - s_b| - rest)^2  (stretch, shear, bend; eq. 3)
//           + up_weight * mean_v max(0, mu_z - s_z)           (upward bias)
//
// in normalized units, with s_z >= 0 (the table) enforced after every step. Rest lengths are the
// flat cloth's (core GridSprings) scaled into the normalized frame.
//
// Stabilization rule (sign descent never settles; it oscillates around a minimum with amplitude
// ~ step): let b_t be the lowest loss seen up to iteration t. Refinement stops at iteration t >= window
// when b_{t - window} - b_t <= rel_tolerance * b_t + abs_tolerance, i.e. the best loss improved by
// less than the tolerance over the last `window` steps, or after max_iterations steps. The result is
// the iterate with the lowest loss (b_t), not the last one.

#include <string>
#include <vector>

#include "core/grid.h"
#include "estimate/gaussian_mesh.h"

namespace refold::estimate {

struct RefineOptions {
  double step = 0.001;              ///< sign-descent step, normalized units (paper: 0.001)
  double spring_weight = 5000.0;    ///< weight of the spring energy (paper: 5000)
  double up_weight = 1000.0;        ///< weight of the upward bias (paper: 1000)
  int max_iterations = 300;         ///< at most this many steps (paper: 300)
  int window = 10;                  ///< stabilization window, iterations (>= 1)
  double rel_tolerance = 1e-3;      ///< stop when the best loss improved by less than this fraction...
  double abs_tolerance = 1e-3;      ///< ...plus this absolute amount over `window` iterations
  double cloth_side = kClothSide;   ///< cloth side, meters (sets the normalized rest lengths)

  /// Throws std::invalid_argument naming the field and the rule.
  void Validate() const;
};

/// The parts of the refinement loss (NLL without the constant ln-sigma term).
struct RefineLoss {
  double nll = 0.0;     ///< sum 1/2 (s - mu)^2 / sigma
  double spring = 0.0;  ///< sum (l - r)^2, unweighted
  double up = 0.0;      ///< mean max(0, mu_z - s_z), unweighted
  double total = 0.0;   ///< nll + spring_weight * spring + up_weight * up
};

struct RefineSummary {
  int iterations = 0;         ///< sign-descent steps taken
  double initial_loss = 0.0;  ///< total loss of the (table-clamped) initial mesh
  double final_loss = 0.0;    ///< total loss of the returned mesh (the best iterate)
  RefineLoss final_terms;     ///< its parts
  bool converged = false;     ///< stopped by the stabilization rule (not by max_iterations)
  double time_ms = 0.0;       ///< wall time of Refine
  std::string message;        ///< one line for logs
};

/// Holds the spring model (immutable after construction); Refine is const and thread-safe.
class Refiner {
 public:
  explicit Refiner(const RefineOptions& options = {});

  const RefineOptions& options() const { return options_; }

  /// Refines `*mesh` (in: the initial mesh, e.g. estimate.mu or the previous frame's result;
  /// out: the refined mesh), all in the normalized frame of `estimate`. Throws InputError on a
  /// malformed estimate or initial mesh.
  RefineSummary Refine(const GaussianMesh& estimate, Points* mesh) const;

  /// The loss at `mesh` and, when `gradient` is given, its gradient (1024 x 3), by the fast
  /// float kernel used in Refine. At kinks (s_z == mu_z, l == 0) the gradient takes 0.
  RefineLoss Loss(const GaussianMesh& estimate, const Points& mesh,
                  Points* gradient = nullptr) const;

  /// The same in double precision by a plain loop over the spring list (the reference the fast
  /// kernel is tested against).
  RefineLoss ReferenceLoss(const GaussianMesh& estimate, const Eigen::MatrixXd& mesh,
                           Eigen::MatrixXd* gradient = nullptr) const;

 private:
  struct Band {                 // the springs (a, a + offset) of one index offset
    int offset = 0;
    std::vector<float> rest;    // [kVertices - offset]
    std::vector<float> weight;  // 1 where the spring exists, else 0
  };
  struct Workspace;
  RefineLoss Evaluate(Workspace& w, bool want_gradient) const;

  RefineOptions options_;
  std::vector<Band> bands_;
  std::vector<std::array<int, 2>> pairs_;  // every spring, for the reference
  std::vector<float> rests_;
};

}  // namespace refold::estimate
