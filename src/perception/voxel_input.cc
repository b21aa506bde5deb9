#include "perception/voxel_input.h"

#include <cmath>

#include "core/error.h"

namespace refold::perception {

double CanonicalHeading::FourFoldOrientation(const Points& p) {
  if (p.rows() < 2) return 0;
  const double cx = p.col(0).cast<double>().mean(), cy = p.col(1).cast<double>().mean();
  double c = 0, s = 0;
  for (int r = 0; r < p.rows(); ++r) {
    const double x = p(r, 0) - cx, y = p(r, 1) - cy;
    const double r2 = x * x + y * y;
    if (r2 <= 0) continue;
    // r^2 e^{4 i phi} = (x + i y)^4 / r^2
    const double re2 = x * x - y * y, im2 = 2 * x * y;
    c += (re2 * re2 - im2 * im2) / r2;
    s += 2 * re2 * im2 / r2;
  }
  if (c == 0 && s == 0) return 0;
  return 0.25 * std::atan2(-s, -c);
}

CanonicalHeading CanonicalHeading::Of(const Points& p, double extra_turn) {
  CanonicalHeading h;
  if (p.rows() < 2) return h;
  h.angle = FourFoldOrientation(p) + extra_turn;
  CanonicalHeading turn_only;
  turn_only.angle = h.angle;
  const Points turned = turn_only.Apply(p);
  h.shift = ((turned.leftCols(2).colwise().minCoeff() + turned.leftCols(2).colwise().maxCoeff()) *
             0.5f).transpose();
  return h;
}

Points CanonicalHeading::Apply(const Points& p) const {
  const float c = static_cast<float>(std::cos(angle)), s = static_cast<float>(std::sin(angle));
  Points q(p.rows(), 3);
  q.col(0) = c * p.col(0) + s * p.col(1) - Eigen::VectorXf::Constant(p.rows(), shift.x());
  q.col(1) = -s * p.col(0) + c * p.col(1) - Eigen::VectorXf::Constant(p.rows(), shift.y());
  q.col(2) = p.col(2);
  return q;
}

Points CanonicalHeading::Undo(const Points& q) const {
  const float c = static_cast<float>(std::cos(angle)), s = static_cast<float>(std::sin(angle));
  const Eigen::VectorXf x = q.col(0).array() + shift.x(), y = q.col(1).array() + shift.y();
  Points p(q.rows(), 3);
  p.col(0) = c * x - s * y;
  p.col(1) = s * x + c * y;
  p.col(2) = q.col(2);
  return p;
}

Points CanonicalHeading::UndoVariances(const Points& v) const {
  const float c2 = static_cast<float>(std::pow(std::cos(angle), 2)),
              s2 = static_cast<float>(std::pow(std::sin(angle), 2));
  Points w(v.rows(), 3);
  w.col(0) = c2 * v.col(0) + s2 * v.col(1);
  w.col(1) = s2 * v.col(0) + c2 * v.col(1);
  w.col(2) = v.col(2);
  return w;
}

VtmHints MakeVtmHints(const Eigen::Vector2f& origin,
                      const std::array<std::pair<int, Eigen::Vector3f>, 2>& held) {
  VtmHints h{};
  h[0] = origin.x();
  h[1] = origin.y();
  for (int hand = 0; hand < 2; ++hand) {
    const auto& [vertex, gripper] = held[hand];
    if (vertex < 0 || vertex >= kVertices || !gripper.allFinite()) continue;
    float* f = h.data() + 2 + 6 * hand;
    f[0] = 1;
    f[1] = gripper.x(), f[2] = gripper.y(), f[3] = gripper.z();
    f[4] = 2.0f * (vertex / kGrid) / (kGrid - 1) - 1;
    f[5] = 2.0f * (vertex % kGrid) / (kGrid - 1) - 1;
  }
  return h;
}

VoxelInput MakeVoxelInput(const Points& world_points, bool canonical_heading) {
  if (world_points.rows() == 0) throw InputError("point cloud has no points");
  CheckFinite(world_points, "point cloud");
  VoxelInput v;
  v.frame = VtmFrame(world_points);
  v.normalized = v.frame.ToNormalized(world_points);
  if (canonical_heading) {
    v.heading = CanonicalHeading::Of(v.normalized);
    v.grid = Voxelize(v.heading.Apply(v.normalized));
  } else {
    v.grid = Voxelize(v.normalized);
  }
  return v;
}

}  // namespace refold::perception
