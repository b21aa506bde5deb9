#pragma once
// Cloth states for the perception tests: flat (turned and shifted), half-folded (the x > 0 half
// folded over onto x < 0 at 3 mm), and a corner lifted by a gripper.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "core/grid.h"

namespace refold::testing {

struct TestScene {
  std::string name;
  Points mesh;
  std::vector<Eigen::Vector3d> grippers;
};

TestScene FlatScene();
TestScene HalfFoldedScene();
/// The corner (0, 31) (near the camera, -x) lifted by rotating the cloth beyond the hinge
/// -u + v = 0.8 up by `angle_deg` (an arc about the hinge); the gripper holds the corner and its
/// forearm reaches over the cloth towards the robot (+x).
TestScene LiftedCornerScene(double angle_deg = 55.0);
std::vector<TestScene> AllScenes();

}  // namespace refold::testing
