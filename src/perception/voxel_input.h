#pragma once
// The VtM net's input from a world point cloud (docs/conventions.md): VtmFrame (translation by
// the centre of the XY bounding box, scale 1.4 / 0.24 per meter), optionally the canonical
// heading (a turn about z that removes the cloud's four-fold orientation, docs/estimation.md),
// then core Voxelize (tanh(3z) boost, z_b in [0, 1), x and y in [-1, 1); points outside dropped
// and counted).

#include <Eigen/Dense>
#include <array>
#include <utility>

#include "core/grid.h"
#include "core/normalize.h"
#include "core/voxel.h"

namespace refold::perception {

/// A turn about z and a re-centring, from the normalized frame into the net's canonical frame:
/// canonical = R(-angle) p - (shift, 0). The identity by default.
///
/// Why: a net trained with the min-over-8-labelings loss on clouds at every turn must switch
/// labeling abruptly at some angle for near-square clouds, and averages two labelings near the
/// switch. The four-fold orientation psi = 1/4 atan2(-S, -C), C + iS = sum r^2 e^{4 i phi} over
/// the points about their centroid, puts a square cloth axis-aligned at any turn (psi is
/// defined modulo 90 degrees, the turn the labelings absorb), so the net never sees a turn loop.
struct CanonicalHeading {
  double angle = 0;                              ///< radians; points are turned by -angle
  Eigen::Vector2f shift = Eigen::Vector2f::Zero();  ///< XY box centre after the turn

  /// The heading of normalized points: angle = psi + extra_turn, psi in (-pi/4, pi/4];
  /// shift re-centres the turned points' XY box. Identity for fewer than 2 points.
  static CanonicalHeading Of(const Points& normalized_points, double extra_turn = 0);
  /// The four-fold orientation psi of the points (radians, (-pi/4, pi/4]).
  static double FourFoldOrientation(const Points& normalized_points);
  bool IsIdentity() const { return angle == 0 && shift.isZero(); }

  Points Apply(const Points& normalized) const;  ///< normalized -> canonical
  Points Undo(const Points& canonical) const;    ///< canonical -> normalized
  /// Per-axis variances (x, y, z columns) from the canonical frame back: the diagonal of
  /// R diag(v) R^T (the off-diagonal term is dropped).
  Points UndoVariances(const Points& canonical_variances) const;
};

struct VoxelInput {
  NormFrame frame;     ///< world <-> normalized; moves the estimate back to the world frame
  Points normalized;   ///< the input points in the normalized workspace (before the heading)
  CanonicalHeading heading;  ///< normalized -> the grid's frame (identity unless asked for)
  VoxelGrid grid;      ///< grid.dropped counts the points outside the workspace
};

/// The VtM's hint inputs (our addition; estimate::VtmConfig::hint_inputs): what a robot knows
/// beside the cloud, in the grid's frame (normalized units, after the canonical heading): the XY
/// of the table's origin, where each sequence's flat cloth starts; then per hand 1 if it holds
/// a vertex, its gripper's position and the held vertex's grid coordinates (2i/31 - 1, 2j/31 - 1,
/// vertex 32 i + j); zeros for a free hand.
///
/// Why: the cloud alone does not say which side of a fold lies on top (a settled half fold is a
/// two-layer rectangle whose crease may lie on either long side), nor which corner a hand lifted;
/// a net given only voxels averages the possibilities. Where the cloth started and which vertex
/// each hand holds tell them apart (what that gains: docs/estimation.md, "Hint inputs").
constexpr int kVtmHints = 14;
using VtmHints = std::array<float, kVtmHints>;

/// `origin`: the table origin's XY in the grid's frame; `held[h]`: hand h's vertex (-1: free) and
/// its gripper in the grid's frame.
VtmHints MakeVtmHints(const Eigen::Vector2f& origin,
                      const std::array<std::pair<int, Eigen::Vector3f>, 2>& held);

/// Throws InputError on an empty cloud or a NaN/infinite coordinate (naming the point).
/// `canonical_heading`: voxelize in the canonical heading frame (models trained that way).
VoxelInput MakeVoxelInput(const Points& world_points, bool canonical_heading = false);

}  // namespace refold::perception
