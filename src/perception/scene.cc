#include "perception/scene.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace refold::perception {
namespace {

struct Box {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes;  // columns: unit axes
  Eigen::Vector3d half;
};

Eigen::Vector3d RobotDir3(const ArmGeometry& arm) {
  Eigen::Vector2d d = arm.robot_direction.normalized();
  return {d.x(), d.y(), 0.0};
}

void HandBoxes(const Eigen::Vector3d& g, const ArmGeometry& arm, Box* finger, Box* forearm) {
  Eigen::Vector3d ax = RobotDir3(arm), az(0, 0, 1);
  Eigen::Vector3d ay = az.cross(ax);
  finger->axes.col(0) = ax;
  finger->axes.col(1) = ay;
  finger->axes.col(2) = az;
  finger->half = {arm.finger_half_x, arm.finger_half_y,
                  0.5 * (arm.finger_below + arm.finger_height)};
  finger->centre = g + az * (0.5 * (arm.finger_height - arm.finger_below));
  const double e = arm.forearm_elevation_deg * M_PI / 180.0;
  Eigen::Vector3d dir = std::cos(e) * ax + std::sin(e) * az;
  Eigen::Vector3d side = ay;
  Eigen::Vector3d up = dir.cross(side).normalized() * -1.0;
  if (up.z() < 0) up = -up;
  Eigen::Vector3d start = g + az * arm.finger_height;
  forearm->axes.col(0) = dir;
  forearm->axes.col(1) = side;
  forearm->axes.col(2) = up;
  forearm->half = {0.5 * arm.forearm_length, arm.forearm_half_width, arm.forearm_half_width};
  forearm->centre = start + dir * (0.5 * arm.forearm_length);
}

void AppendBox(const Box& b, SceneMaterial m, std::vector<SceneTriangle>* out) {
  Eigen::Vector3d corner[8];
  for (int k = 0; k < 8; ++k) {
    Eigen::Vector3d s((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
    corner[k] = b.centre + b.axes * s.cwiseProduct(b.half);
  }
  static const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                  {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    out->push_back({{corner[q[0]], corner[q[1]], corner[q[2]]}, m});
    out->push_back({{corner[q[0]], corner[q[2]], corner[q[3]]}, m});
  }
}

bool InsideBox(const Box& b, const Eigen::Vector3d& p, double margin) {
  Eigen::Vector3d l = b.axes.transpose() * (p - b.centre);
  return (l.cwiseAbs().array() <= (b.half.array() + margin)).all();
}

}  // namespace

void ArmGeometry::Validate() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("ArmGeometry.") + name + " must be positive");
    }
  };
  positive(finger_half_x, "finger_half_x");
  positive(finger_half_y, "finger_half_y");
  positive(finger_height, "finger_height");
  positive(forearm_half_width, "forearm_half_width");
  positive(forearm_length, "forearm_length");
  if (!(finger_below >= 0)) throw std::invalid_argument("ArmGeometry.finger_below must be >= 0");
  if (!(forearm_elevation_deg >= 0 && forearm_elevation_deg <= 90)) {
    throw std::invalid_argument("ArmGeometry.forearm_elevation_deg must be in [0, 90]");
  }
  if (!(robot_direction.norm() > 1e-9) || !robot_direction.allFinite()) {
    throw std::invalid_argument("ArmGeometry.robot_direction must be a non-zero XY vector");
  }
}

void AppendHandTriangles(const Eigen::Vector3d& grasp, const ArmGeometry& arm,
                         std::vector<SceneTriangle>* out) {
  Box finger, forearm;
  HandBoxes(grasp, arm, &finger, &forearm);
  AppendBox(finger, SceneMaterial::kGripper, out);
  AppendBox(forearm, SceneMaterial::kArm, out);
}

bool InsideHand(const Eigen::Vector3d& p, const Eigen::Vector3d& grasp, const ArmGeometry& arm,
                double margin) {
  Box finger, forearm;
  HandBoxes(grasp, arm, &finger, &forearm);
  return InsideBox(finger, p, margin) || InsideBox(forearm, p, margin);
}

double HandsMinZ(const std::vector<Eigen::Vector3d>& grippers, const ArmGeometry& arm) {
  double z = std::numeric_limits<double>::infinity();
  std::vector<SceneTriangle> tris;
  for (const auto& g : FiniteGrippers(grippers)) AppendHandTriangles(g, arm, &tris);
  for (const auto& t : tris) {
    for (const auto& v : t.v) z = std::min(z, v.z());
  }
  return z;
}

std::vector<Eigen::Vector3d> FiniteGrippers(const std::vector<Eigen::Vector3d>& grippers) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& g : grippers) {
    if (g.allFinite()) out.push_back(g);
  }
  return out;
}

}  // namespace refold::perception
