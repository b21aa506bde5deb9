#pragma once
// The mutable half of the simulator: positions, velocities, the table's offset and the
// grippers. A plain value type: copying a State forks a rollout.

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "core/grid.h"
#include "sim/model.h"

namespace refold::sim {

struct State {
  /// Positions (world frame, m) and velocities (m/s), structure of arrays, n each.
  std::vector<float> x, y, z;
  std::vector<float> vx, vy, vz;
  /// Table offset in XY from its initial pose, m (the table top stays at z = 0).
  Eigen::Vector2d table = Eigen::Vector2d::Zero();
  /// Vertex held by hand 0 / hand 1, -1 when the hand holds nothing.
  std::array<int, 2> grasped = {-1, -1};
  /// Gripper positions (world, m); NaN when the hand holds nothing.
  std::array<Eigen::Vector3d, 2> hands = {
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()),
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN())};
  int frame = 0;  ///< frames stepped since StateFromMesh
  /// Plastic rest values of the isometric bending's interior stencils (n . L, m; Model::
  /// bend_stencils[0] order), empty: all zero, a cloth never creased.
  std::vector<float> bend_rest;

  /// Positions as an n x 3 mesh.
  Points Positions() const;
  Eigen::Vector3d Position(int i) const { return {x[i], y[i], z[i]}; }
  bool holding(int hand) const { return grasped[hand] >= 0; }
};

/// A state at rest at the given mesh (world frame, m). Under plastic isometric bending the
/// mesh's creases are taken as set: each stencil's rest value is what is bent past the yield,
/// so a folded mesh stays folded. Throws InputError unless `mesh` is a finite 32x32 grid mesh.
State StateFromMesh(const Model& model, const Points& mesh);

/// Hand `hand` (0 or 1) takes vertex `vertex`: from now on the vertex moves with the gripper,
/// which starts at the vertex's position. Throws std::invalid_argument for a bad hand or vertex
/// index, or a vertex the other hand holds.
void Grasp(const Model& model, State* state, int hand, int vertex);

/// Hand 0 or 1 lets go; the vertex keeps the gripper's last velocity. No-op if it holds nothing.
void Release(State* state, int hand);

}  // namespace refold::sim
