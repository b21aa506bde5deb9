#pragma once
// The geometry of a perceived scene: the table, the cloth mesh, and the robot's grippers and
// forearms as simple solids at the gripper positions. The robot stands on the +x side of the
// table by default (ArmGeometry::robot_direction); its forearms rise from each gripper towards it.

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "core/grid.h"

namespace refold::perception {

/// What a pixel shows (RgbdFrame::material values). Not `Material`: that is the simulator's
/// cloth material (sim/model.h).
enum class SceneMaterial : uint8_t { kNothing = 0, kTable = 1, kFloor = 2, kCloth = 3, kGripper = 4,
                                kArm = 5 };

/// Simple solids for one hand: a finger block around the grasp point and a forearm box that
/// rises from the top of the block towards the robot.
struct ArmGeometry {
  double finger_half_x = 0.012;   ///< finger block half size along the robot direction, m
  double finger_half_y = 0.022;   ///< finger block half size across it, m
  double finger_below = 0.008;    ///< how far the block reaches below the grasp point, m
  double finger_height = 0.06;    ///< block height above the grasp point, m
  double forearm_half_width = 0.035;  ///< half the forearm's square cross-section, m
  double forearm_length = 0.40;       ///< m
  double forearm_elevation_deg = 35;  ///< angle of the forearm above the table plane
  /// XY direction from the table towards the robot (normalized on use).
  Eigen::Vector2d robot_direction = Eigen::Vector2d(1, 0);
  void Validate() const;
};

struct SceneTriangle {
  std::array<Eigen::Vector3d, 3> v;  ///< world, meters
  SceneMaterial material = SceneMaterial::kNothing;
};

/// Appends the 24 triangles (finger block + forearm) of a hand at `grasp` (world, meters).
void AppendHandTriangles(const Eigen::Vector3d& grasp, const ArmGeometry& arm,
                         std::vector<SceneTriangle>* out);

/// True when `p` lies inside a hand's solids grown by `margin` meters.
bool InsideHand(const Eigen::Vector3d& p, const Eigen::Vector3d& grasp, const ArmGeometry& arm,
                double margin);

/// The lowest point (world z, meters) of the hands' solids; +inf without hands. Points below it
/// minus the margin cannot be inside a hand (a cheap pre-test for InsideHand).
double HandsMinZ(const std::vector<Eigen::Vector3d>& grippers, const ArmGeometry& arm);

/// Finite gripper positions only (a hand that holds nothing has NaN coordinates).
std::vector<Eigen::Vector3d> FiniteGrippers(const std::vector<Eigen::Vector3d>& grippers);

}  // namespace refold::perception
