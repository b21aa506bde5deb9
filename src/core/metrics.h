#pragma once
// Error measures of the paper's tables. Meshes are in the world frame (meters) unless named
// otherwise; errors are in cloth-side units (distance / cloth side, equal to normalized
// distance / 1.4).

#include <string>

#include "core/grid.h"

namespace refold {

/// Mean Euclidean distance between corresponding vertices, divided by `side`.
double MeanVertexError(const Points& a, const Points& b, double side = kClothSide);

/// Minimum of MeanVertexError(ApplySymmetry(truth, k), estimate) over the 8 labelings;
/// `best_symmetry`, when given, receives the minimizing k.
double MinSymmetryVertexError(const Points& truth, const Points& estimate,
                              int* best_symmetry = nullptr, double side = kClothSide);

/// Mean squared error over all vertex coordinates in normalized units (the trigger and the
/// corrector's loss). Translation-free, so no frame is needed: world meshes in, kNormScale applied.
double NormalizedMse(const Points& a, const Points& b);

/// Where an outcome is compared with its goal (docs/conventions.md, "Goal frame").
/// kWorld: vertex by vertex where they lie on the table. kCloth: after moving the outcome in XY
/// so that the centre of its XY bounding box is the goal's, as the paper's normalized format
/// centres every shape (§IV-A-2): only the cloth's shape and orientation count, not where on
/// the table it lies (a push that carries the whole cloth costs nothing by itself).
enum class GoalFrame { kWorld, kCloth };
/// "world" or "cloth"; InputError otherwise.
GoalFrame ParseGoalFrame(const std::string& name);
std::string ToString(GoalFrame frame);

/// `shape` as it is compared with `goal` in `frame`: itself (kWorld), or moved in XY so that
/// its XY bounding-box centre is the goal's (kCloth).
Points InGoalFrame(const Points& shape, const Points& goal, GoalFrame frame);

/// Options of the XY-projection IoU.
struct IouOptions {
  double pixel = 0.001;  ///< raster cell size, meters (1 mm: 240 cells along the flat cloth)
};

/// Area of the XY projection of a grid mesh (its triangles filled), m^2, counted on a raster of
/// `pixel` m cells (the cells whose centre a triangle covers).
double XyArea(const Points& mesh, double pixel);

/// Intersection over union of the XY projections of two grid meshes (their triangles filled),
/// rasterized on a common grid covering both. Returns 1 when both are empty.
double XyIou(const Points& a, const Points& b, const IouOptions& options = {});

}  // namespace refold
