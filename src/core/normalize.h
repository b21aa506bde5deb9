#pragma once
// The normalized network workspace (paper §IV-A-2; docs/conventions.md): one uniform scale of
// 1.4 / 0.24 per meter after translating the XY centre of a reference shape to the origin.
// z is never translated: the table stays at z = 0.

#include <Eigen/Dense>

#include "core/grid.h"

namespace refold {

constexpr double kNormScale = 1.4 / kClothSide;  ///< normalized units per meter

/// A world <-> normalized transform: n = kNormScale * (p - (centre.x, centre.y, 0)).
struct NormFrame {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< world XY, meters

  Points ToNormalized(const Points& world) const;
  Points ToWorld(const Points& normalized) const;
  /// Displacements (hand motions) only scale.
  static Eigen::Vector3d VectorToNormalized(const Eigen::Vector3d& world) {
    return world * kNormScale;
  }
  static Eigen::Vector3d VectorToWorld(const Eigen::Vector3d& normalized) {
    return normalized / kNormScale;
  }
};

/// The centre of the bounding box of the points' XY projection, world meters.
/// Throws InputError on an empty or non-finite cloud.
Eigen::Vector2d XyBoxCentre(const Points& points);

/// The VtM frame of an input cloud (bounding-box centring of its XY projection). The ground truth
/// of a training sample goes through the same frame as its input.
NormFrame VtmFrame(const Points& input_points);

/// The predictor/corrector frame of a manipulation: centred on the XY bounding box of the
/// cloth at the manipulation's first frame; the goal and hand motions share it.
NormFrame ManipulationFrame(const Points& first_frame_mesh);

}  // namespace refold
