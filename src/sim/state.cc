#include "sim/state.h"

#include <stdexcept>
#include <string>

#include "sim/step.h"

namespace refold::sim {

Points State::Positions() const {
  Points p(static_cast<int>(x.size()), 3);
  for (int i = 0; i < p.rows(); ++i) p.row(i) << x[i], y[i], z[i];
  return p;
}

State StateFromMesh(const Model& model, const Points& mesh) {
  CheckGridMesh(mesh, "simulator start mesh");
  State s;
  s.x.resize(model.n);
  s.y.resize(model.n);
  s.z.resize(model.n);
  for (int i = 0; i < model.n; ++i) {
    s.x[i] = mesh(i, 0);
    s.y[i] = mesh(i, 1);
    s.z[i] = mesh(i, 2);
  }
  s.vx.assign(model.n, 0.0f);
  s.vy.assign(model.n, 0.0f);
  s.vz.assign(model.n, 0.0f);
  PlasticFlow(model, &s);
  return s;
}

void Grasp(const Model& model, State* state, int hand, int vertex) {
  if (hand < 0 || hand > 1) {
    throw std::invalid_argument("Grasp: hand must be 0 or 1, got " + std::to_string(hand));
  }
  if (vertex < 0 || vertex >= model.n) {
    throw std::invalid_argument("Grasp: vertex must be in [0, " + std::to_string(model.n) +
                                "), got " + std::to_string(vertex));
  }
  if (state->grasped[1 - hand] == vertex) {
    throw std::invalid_argument("Grasp: vertex " + std::to_string(vertex) +
                                " is already held by the other hand");
  }
  state->grasped[hand] = vertex;
  state->hands[hand] = state->Position(vertex);
}

void Release(State* state, int hand) {
  if (hand < 0 || hand > 1) {
    throw std::invalid_argument("Release: hand must be 0 or 1, got " + std::to_string(hand));
  }
  state->grasped[hand] = -1;
  state->hands[hand].setConstant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace refold::sim
