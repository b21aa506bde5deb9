#pragma once
// The sensor stage of the online cycle (docs/architecture.md): what the robot has of the world
// at a check. In the simulated experiments a Sensor looks at the world's state and gives either
// the simulator's mesh as it is (the `sim` estimate path, the paper's isolated correction
// experiment) or a noisy synthetic RGBD frame of it (`rgbd`, `rgbd-model`). Nothing after the
// sensor sees the world's state. A robot fills an Observation from its own camera and
// kinematics instead.

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/grid.h"
#include "estimate/rgbd_pipeline.h"
#include "sim/model.h"
#include "sim/state.h"

namespace refold::correct {

/// What the robot knows of one hand from its own kinematics, not from the cloth.
struct HandState {
  int grasped = -1;  ///< the vertex it holds, in the start mesh's labeling (-1: none)
  Eigen::Vector3d gripper = Eigen::Vector3d::Zero();  ///< the gripper's position, world m
  bool holding() const { return grasped >= 0; }
};

/// What the estimator gets at one check.
struct Observation {
  std::array<HandState, 2> hands;
  /// The cloth's mesh (world), from MeshSensor; empty from a camera.
  Points mesh;
  /// A camera frame (estimate/camera_frame.h), from RgbdSensor; null otherwise.
  std::shared_ptr<const estimate::CameraFrame> camera;
  /// The grippers of the hands that hold something, world m (hand 0's first).
  std::vector<Eigen::Vector3d> HeldGrippers() const;
};

/// The camera frame of `seen`; std::invalid_argument naming `who` when it has none.
const estimate::CameraFrame& CameraFrameOf(const Observation& seen, const char* who);

/// World → observation.
class Sensor {
 public:
  virtual ~Sensor() = default;
  /// Called once before a manipulation.
  virtual void Begin() {}
  /// What the sensor gives of the simulated world now (it may only look, not touch).
  virtual Observation Observe(const sim::Model& world, const sim::State& state) = 0;
};

/// The simulator's mesh and the hands' grasps, exactly.
class MeshSensor : public Sensor {
 public:
  Observation Observe(const sim::Model& world, const sim::State& state) override;
};

/// The simulated RGBD camera (estimate::SimulatedCamera): the cloth, grippers and forearms from
/// the default camera with sensor noise, seeded per frame from `seed`.
class RgbdSensor : public Sensor {
 public:
  explicit RgbdSensor(uint64_t seed = 0);
  void Begin() override;
  Observation Observe(const sim::Model& world, const sim::State& state) override;

 private:
  estimate::SimulatedCamera camera_;
};

/// The hands as the robot's kinematics know them in the simulated world.
std::array<HandState, 2> HandsOf(const sim::State& state);

}  // namespace refold::correct
