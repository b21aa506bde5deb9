#pragma once
// Fitting a predicted mesh to an observed point cloud (our addition; docs/estimation.md, "Model
// tracking"). The prior is a good guess of the shape (the robot's simulation of its own
// motions), so the fit only has to take up what the model missed: a pushed table, a slip. It
// keeps the prior's local shape (every spring of the grid keeps its length in the prior) and
// moves the mesh until what the camera would see of it looks like what the camera saw.
//
// Each round compares two clouds (both thinned to one centroid per cube of a world-fixed grid)
// on the current mesh: the observed one and the one the camera
// would see of the mesh itself (`synthetic`: e.g. the mesh rendered and back-projected like the
// observation). For each cloud every point is matched to its nearest vertex, and every vertex in
// view (a synthetic point within visible_distance of it) to its nearest point; a vertex's anchor
// is the mean of its matches (farther than max_match_distance: outliers). The vertex then moves
// by data_step times (observed anchor - synthetic anchor), or towards its observed anchor when
// it has no synthetic one; `iterations` Gauss-Seidel sweeps project every spring (stretch,
// shear, bend; core/springs.h) back to its length in the prior (bend springs at half
// strength), held vertices go back to their grippers (whose positions the robot knows), and
// nothing goes under the table.
//
// Why the difference of two anchors and not the anchor itself: a vertex's anchor is biased (at
// an edge its points all lie inside the cloth) and aliased (in the interior of a flat part each
// point has a vertex under it however the cloth slid in its plane). Both clouds have the same
// bias and aliasing, so their difference is what the mesh must still move: in the interior
// nothing, at the edges the slide, which the springs carry inwards. A mesh that is right does
// not move at all. What the camera cannot see keeps the prior's shape. Of the meshes the rounds
// pass through (the prior included), the one whose anchors differ least is returned: where the
// view is poor (a flap coming down onto the base) a round can make things worse. With
// accept_ratio < 1 it must also differ clearly less than the prior's, or the prior stands.

#include <Eigen/Dense>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/grid.h"

namespace refold::estimate {

struct PointFitOptions {
  int rounds = 8;                    ///< comparison rounds (>= 1)
  int iterations = 40;               ///< spring sweeps per round (>= 1)
  double data_step = 0.3;            ///< fraction of the way to its target a vertex moves per sweep, (0, 1]
  double spacing = 0.004;            ///< m: each cloud is thinned to one centroid per cube this big
  double max_match_distance = 0.03;  ///< m: a match farther than this is an outlier
  double visible_distance = 0.0035;  ///< m: a vertex with a synthetic point this near is in view
  /// The fitted mesh is returned only when its residual is under this fraction of the prior's;
  /// otherwise the prior is. Fitting a right mesh to noisy points also lowers the residual (by
  /// 15-40 % on the rendered frames of docs/correction.md, "Tracking with the robot's model"),
  /// and taking such a fit only adds the noise. 1: any round that lowers it, (0, 1]. 0.6: under
  /// what fits of a right prior to the noise reach (0.59 at the least; `rgbd-model`'s default,
  /// `--fit-accept-ratio`).
  double accept_ratio = 0.6;
  /// Throws std::invalid_argument naming the field and the rule.
  void Validate() const;
};

struct PointFitResult {
  Points mesh;                  ///< the fitted mesh, world frame, meters
  /// mean distance, m, of the observed points to their nearest vertex: before and after
  double distance_before = 0, distance_after = 0;
  /// mean length, m, of the moves the anchors ask for (the difference of observed and
  /// synthetic anchor; in the interior its part along the normal) over the vertices with
  /// observed matches: at the prior and at the returned mesh (the lowest over the rounds)
  double residual_before = 0, residual_after = 0;
  bool kept_prior = false;      ///< the prior was returned (no round, or none under accept_ratio)
  int rounds = 0;
  double time_ms = 0;
};

/// A vertex held at a known position (world, m).
using Pin = std::pair<int, Eigen::Vector3d>;
/// What the camera would see of a mesh (world points, m).
using SyntheticView = std::function<Points(const Points& mesh)>;

/// Fits `prior` (world mesh, 32 x 32 grid) to `observed` (world points, m). Throws InputError on
/// a prior that is not a finite 1024-vertex mesh, an empty or non-finite cloud, or a pin with a
/// bad vertex or a non-finite position.
PointFitResult FitToPoints(const Points& prior, const Points& observed, const std::vector<Pin>& pins,
                           const SyntheticView& synthetic, const PointFitOptions& options = {});

}  // namespace refold::estimate
