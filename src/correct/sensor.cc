#include "correct/sensor.h"

#include <stdexcept>
#include <string>

namespace refold::correct {

std::vector<Eigen::Vector3d> Observation::HeldGrippers() const {
  std::vector<Eigen::Vector3d> g;
  for (const HandState& h : hands) {
    if (h.holding()) g.push_back(h.gripper);
  }
  return g;
}

const estimate::CameraFrame& CameraFrameOf(const Observation& seen, const char* who) {
  if (!seen.camera) {
    throw std::invalid_argument(std::string(who) +
                                ": the observation has no camera frame (it needs an RgbdSensor)");
  }
  return *seen.camera;
}

std::array<HandState, 2> HandsOf(const sim::State& state) {
  std::array<HandState, 2> hands;
  for (int h = 0; h < 2; ++h) {
    if (state.holding(h)) hands[h] = {state.grasped[h], state.hands[h]};
  }
  return hands;
}

Observation MeshSensor::Observe(const sim::Model& /*world*/, const sim::State& state) {
  Observation o;
  o.hands = HandsOf(state);
  o.mesh = state.Positions();
  return o;
}

RgbdSensor::RgbdSensor(uint64_t seed) : camera_(seed) {}

void RgbdSensor::Begin() { camera_.Reset(); }

Observation RgbdSensor::Observe(const sim::Model& /*world*/, const sim::State& state) {
  Observation o;
  o.hands = HandsOf(state);
  o.camera = camera_.Capture(state.Positions(), o.HeldGrippers());
  return o;
}

}  // namespace refold::correct
