#include "perception/test/test_scenes.h"

#include <cmath>

namespace refold::testing {

TestScene FlatScene() {
  Points m = FlatCloth();
  const float a = static_cast<float>(15.0 * M_PI / 180.0);
  Points r(kVertices, 3);
  for (int v = 0; v < kVertices; ++v) {
    r(v, 0) = std::cos(a) * m(v, 0) - std::sin(a) * m(v, 1) + 0.02f;
    r(v, 1) = std::sin(a) * m(v, 0) + std::cos(a) * m(v, 1) - 0.03f;
    r(v, 2) = 0.0f;
  }
  return {"flat", r, {}};
}

TestScene HalfFoldedScene() {
  Points m = FlatCloth();
  for (int v = 0; v < kVertices; ++v) {
    if (m(v, 0) > 0) {
      m(v, 0) = -m(v, 0);
      m(v, 2) = 0.003f;
    }
  }
  return {"half-folded", m, {}};
}

TestScene LiftedCornerScene(double angle_deg) {
  Points m = FlatCloth();
  const double side = kClothSide;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Vector3d hinge(-0.4 * 0.5 * side, 0.4 * 0.5 * side, 0);  // -u + v = 0.8
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis).toRotationMatrix();
  for (int v = 0; v < kVertices; ++v) {
    Eigen::Vector2d g = Geodesic(v);
    if (-g.x() + g.y() <= 0.8) continue;
    Eigen::Vector3d p = m.row(v).cast<double>().transpose();
    m.row(v) = (hinge + r * (p - hinge)).cast<float>().transpose();
  }
  TestScene s{"lifted-corner", m, {}};
  s.grippers.push_back(m.row(VertexIndex(0, 31)).cast<double>().transpose());
  return s;
}

std::vector<TestScene> AllScenes() { return {FlatScene(), HalfFoldedScene(), LiftedCornerScene()}; }

}  // namespace refold::testing
