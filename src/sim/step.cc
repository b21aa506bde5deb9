#include "sim/step.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "sim/collision.h"
#include "sim/constraints.h"

namespace refold::sim {
namespace {

// Per-thread scratch buffers, so that StepFrame needs nothing but (model, state) and states
// stay plain values. Nothing here carries over between frames.
struct Workspace {
  std::vector<float> px, py, pz;   // positions at the start of the substep
  std::vector<float> bx, by, bz;   // positions when the collision list was built
  std::vector<float> w;            // inverse masses, zero for held vertices
  std::vector<Packed> packed;      // positions during the constraint sweeps
  std::vector<Packed> bend_lambda;  // isometric bending multipliers, one per stencil
  std::vector<float> bend_factor;   // per stencil, -omega / BendDenominator, for this frame
  std::array<std::vector<float>, 2> tether;  // max distance of each vertex from held vertex h
  CollisionPairs pairs;
  std::vector<int> touching;       // pairs in contact in this substep
  HashGrid grid;
  void Resize(int n) {
    for (auto* v : {&px, &py, &pz, &bx, &by, &bz, &w}) v->resize(n);
  }
};

Workspace& ThreadWorkspace() {
  thread_local Workspace ws;
  return ws;
}

void BuildPairs(const Model& model, const State& s, float radius, Workspace* ws) {
  FindCollisionPairs(model, s.x.data(), s.y.data(), s.z.data(), radius, &ws->grid, &ws->pairs);
  std::copy(s.x.begin(), s.x.end(), ws->bx.begin());
  std::copy(s.y.begin(), s.y.end(), ws->by.begin());
  std::copy(s.z.begin(), s.z.end(), ws->bz.begin());
}

// Largest squared displacement of any vertex since the candidate list was built.
float MaxMoved2(const State& s, const Workspace& ws) {
  float m = 0;
  for (size_t i = 0; i < s.x.size(); ++i) {
    float dx = s.x[i] - ws.bx[i], dy = s.y[i] - ws.by[i], dz = s.z[i] - ws.bz[i];
    m = std::max(m, dx * dx + dy * dy + dz * dz);
  }
  return m;
}

// The positions packed for the constraint sweeps (Packed) and back.
void Pack(const State& s, Workspace* ws) {
  ws->packed.resize(s.x.size());
  for (size_t i = 0; i < s.x.size(); ++i) ws->packed[i] = Packed{s.x[i], s.y[i], s.z[i], 0.0f};
}

void Unpack(const Workspace& ws, State* s) {
  for (size_t i = 0; i < s->x.size(); ++i) {
    s->x[i] = ws.packed[i][0];
    s->y[i] = ws.packed[i][1];
    s->z[i] = ws.packed[i][2];
  }
}

// One sweep over the first `sets` constraint sets (model.constraints order).
void ProjectDistances(const Model& model, int sets, Packed* p, const float* w, float dt2) {
  for (int k = 0; k < sets; ++k) {
    const ConstraintSet& set = model.constraints[k];
    const float alpha_tilde = set.compliance / dt2;
    for (int c = 0, m = set.size(); c < m; ++c) {
      const int i = set.a[c], j = set.b[c];
      ProjectDistance(p[i], p[j], w[i], w[j], set.rest[c], alpha_tilde);
    }
  }
}

// Strain limiting: every stretch and shear edge (sets 0 and 1) longer than `factor` times its
// rest length is put back to it, split by inverse mass (one sweep in the sets' colour order).
void LimitStrain(const Model& model, float factor, State* s, const float* w) {
  float* x = s->x.data();
  float* y = s->y.data();
  float* z = s->z.data();
  for (int k = 0; k < 2 && k < static_cast<int>(model.constraints.size()); ++k) {
    const ConstraintSet& set = model.constraints[k];
    for (int c = 0, m = set.size(); c < m; ++c) {
      const int i = set.a[c], j = set.b[c];
      const float dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
      const float len2 = dx * dx + dy * dy + dz * dz, max_len = factor * set.rest[c];
      if (len2 <= max_len * max_len) continue;
      const float wsum = w[i] + w[j];
      if (wsum == 0.0f) continue;
      const float len = std::sqrt(len2);
      const float f = (len - max_len) / (len * wsum);
      x[i] += w[i] * f * dx, y[i] += w[i] * f * dy, z[i] += w[i] * f * dz;
      x[j] -= w[j] * f * dx, y[j] -= w[j] * f * dy, z[j] -= w[j] * f * dz;
    }
  }
}

// Isometric bending: options.bend_iterations sweeps over each stencil set, the multipliers
// (3 per stencil, zero at the start of the substep) accumulated over the sweeps
// (sim/constraints.h, ProjectBendStencil), each step over-relaxed by
// options.bend_over_relaxation; the interior stencils bend towards their plastic rest values
// (State::bend_rest, empty: flat).
template <int kPoints>
void ProjectStencils(const BendStencilSet& set, Packed* p, const float* w, float alpha_tilde,
                     const float* factor, const float* rest, Packed* lambda) {
  const int* v = set.v.data();
  for (int c = 0, m = set.size(); c < m; ++c) {
    ProjectBendStencil<kPoints>(p, v + kPoints * c, w, alpha_tilde, factor[c],
                                rest ? rest[c] : 0.0f, lambda[c]);
  }
}

// The stencils' step factors for this frame's inverse masses (held vertices have none).
void BendFactors(const Model& model, Workspace* ws, float dt2) {
  ws->bend_factor.resize(model.BendStencilCount());
  const float omega = static_cast<float>(model.options.bend_over_relaxation);
  float* f = ws->bend_factor.data();
  for (const BendStencilSet& set : model.bend_stencils) {
    const float alpha_tilde = set.compliance / dt2;
    for (int c = 0, m = set.size(); c < m; ++c, ++f) {
      const int* v = set.v.data() + set.points * c;
      *f = -omega / (set.points == 5 ? BendDenominator<5>(v, ws->w.data(), alpha_tilde)
                                     : BendDenominator<3>(v, ws->w.data(), alpha_tilde));
    }
  }
}

void ProjectBending(const Model& model, const State& s, Workspace* ws, float dt2) {
  std::fill(ws->bend_lambda.begin(), ws->bend_lambda.end(), Packed{});
  const float* w = ws->w.data();
  const float* rest = s.bend_rest.empty() ? nullptr : s.bend_rest.data();
  for (int it = 0; it < model.options.bend_iterations; ++it) {
    Packed* lambda = ws->bend_lambda.data();
    const float* factor = ws->bend_factor.data();
    for (const BendStencilSet& set : model.bend_stencils) {
      const float alpha_tilde = set.compliance / dt2;
      if (set.points == 5) {
        ProjectStencils<5>(set, ws->packed.data(), w, alpha_tilde, factor, rest, lambda);
      } else {
        ProjectStencils<3>(set, ws->packed.data(), w, alpha_tilde, factor, nullptr, lambda);
      }
      lambda += set.size();
      factor += set.size();
    }
  }
}

// Tether lengths for the vertices held now: (1 + slack) times the rest distance.
void TetherLengths(const Model& model, const State& s, Workspace* ws) {
  const double slack = 1.0 + model.options.tether_slack;
  for (int h = 0; h < 2; ++h) {
    if (!s.holding(h)) continue;
    ws->tether[h].resize(model.n);
    for (int i = 0; i < model.n; ++i) {
      ws->tether[h][i] = static_cast<float>(slack * model.RestDistance(s.grasped[h], i));
    }
  }
}

// Tethers from every free vertex to each held vertex (sim/constraints.h, ProjectTether).
void ProjectTethers(const Model& model, State* s, const Workspace& ws) {
  if (model.options.tether_slack < 0) return;
  for (int h = 0; h < 2; ++h) {
    if (!s->holding(h)) continue;
    const int held = s->grasped[h];
    const float hx = s->x[held], hy = s->y[held], hz = s->z[held];
    const float* len = ws.tether[h].data();
    for (int i = 0; i < model.n; ++i) {
      if (ws.w[i] == 0.0f) continue;
      ProjectTether(s->x[i], s->y[i], s->z[i], hx, hy, hz, len[i]);
    }
  }
}

void ProjectPairs(const Model& model, State* s, Workspace& ws) {
  float* x = s->x.data();
  float* y = s->y.data();
  float* z = s->z.data();
  const float mu_s = static_cast<float>(model.cloth_mu_s);
  const float mu_k = static_cast<float>(model.cloth_mu_k);
  const CollisionPairs& p = ws.pairs;
  ws.touching.clear();
  for (int c = 0, m = p.size(); c < m; ++c) {
    int i = p.a[c], j = p.b[c];
    if (ProjectPair(x[i], y[i], z[i], x[j], y[j], z[j], ws.px[i], ws.py[i], ws.pz[i], ws.px[j],
                    ws.py[j], ws.pz[j], ws.w[i], ws.w[j], p.target[c], mu_s, mu_k)) {
      ws.touching.push_back(c);
    }
  }
}

void InelasticPairs(State* s, const Workspace& ws) {
  for (int c : ws.touching) {
    int i = ws.pairs.a[c], j = ws.pairs.b[c];
    InelasticPair(s->x[i], s->y[i], s->z[i], s->x[j], s->y[j], s->z[j], s->vx[i], s->vy[i],
                  s->vz[i], s->vx[j], s->vy[j], s->vz[j], ws.w[i], ws.w[j]);
  }
}

// A substep's prediction: the positions before it kept in ws->p*, gravity and drag moving the
// free vertices (pinned ones, inverse mass 0, stay).
void PredictFreeVertices(const Model& model, float drag, float g_dt, float dt, State* state,
                         Workspace* ws) {
  State& s = *state;
  float* x = s.x.data();
  float* y = s.y.data();
  float* z = s.z.data();
  for (int i = 0; i < model.n; ++i) {
    ws->px[i] = x[i];
    ws->py[i] = y[i];
    ws->pz[i] = z[i];
    if (model.inv_mass[i] == 0.0f) continue;
    float vx = s.vx[i] * drag, vy = s.vy[i] * drag, vz = (s.vz[i] - g_dt) * drag;
    x[i] += vx * dt;
    y[i] += vy * dt;
    z[i] += vz * dt;
  }
}

// Held vertices follow their gripper, moved once per substep (position only: the velocity is
// derived from it afterwards, never applied on top of it).
void MoveHeldVertices(const std::array<Eigen::Vector3d, 2>& hand_step, State* state) {
  State& s = *state;
  for (int h = 0; h < 2; ++h) {
    if (!s.holding(h)) continue;
    s.hands[h] += hand_step[h];
    const int v = s.grasped[h];
    s.x[v] = static_cast<float>(s.hands[h].x());
    s.y[v] = static_cast<float>(s.hands[h].y());
    s.z[v] = static_cast<float>(s.hands[h].z());
  }
}

// XPBD's velocity: the substep's displacement over its time.
void VelocitiesFromPositions(const Workspace& ws, float inv_dt, State* state) {
  State& s = *state;
  const int n = static_cast<int>(s.x.size());
  for (int i = 0; i < n; ++i) {
    s.vx[i] = (s.x[i] - ws.px[i]) * inv_dt;
    s.vy[i] = (s.y[i] - ws.py[i]) * inv_dt;
    s.vz[i] = (s.z[i] - ws.pz[i]) * inv_dt;
  }
}

}  // namespace

void StepFrame(const Model& model, State* state, const std::array<Eigen::Vector3d, 2>& hand_motion,
               const Eigen::Vector2d& table_motion) {
  State& s = *state;
  const int n = model.n;
  const int substeps = model.options.substeps;
  const float dt = static_cast<float>(model.dt);
  const float dt2 = dt * dt;
  const float inv_dt = 1.0f / dt;
  const float g_dt = static_cast<float>(model.options.gravity * model.dt);
  const float drag = static_cast<float>(std::exp(-model.material.damping * model.dt));
  const float tdx = static_cast<float>(table_motion.x() / substeps);
  const float tdy = static_cast<float>(table_motion.y() / substeps);
  const float table_mu_s = static_cast<float>(model.table_mu_s);
  const float table_mu_k = static_cast<float>(model.table_mu_k);
  const bool collide = model.options.self_collision;
  const float radius = static_cast<float>(model.options.thickness + model.options.collision_margin);
  // a pair's distance shrinks by at most twice the largest displacement since the list was built
  const float rebuild2 = static_cast<float>(0.25 * model.options.collision_margin *
                                            model.options.collision_margin);

  Workspace& ws = ThreadWorkspace();
  ws.Resize(n);
  std::copy(model.inv_mass.begin(), model.inv_mass.end(), ws.w.begin());
  std::array<Eigen::Vector3d, 2> hand_step;
  for (int h = 0; h < 2; ++h) {
    hand_step[h] = hand_motion[h] / substeps;
    if (s.holding(h)) ws.w[s.grasped[h]] = 0.0f;
  }
  ws.bend_lambda.resize(model.BendStencilCount());
  BendFactors(model, &ws, dt2);
  if (collide) BuildPairs(model, s, radius, &ws);
  if (model.options.tether_slack >= 0) TetherLengths(model, s, &ws);

  float* x = s.x.data();
  float* y = s.y.data();
  float* z = s.z.data();
  for (int step = 0; step < substeps; ++step) {
    PredictFreeVertices(model, drag, g_dt, dt, &s, &ws);
    MoveHeldVertices(hand_step, &s);
    s.table.x() += table_motion.x() / substeps;
    s.table.y() += table_motion.y() / substeps;

    // every constraint set, the bending, then extra sweeps over stretch and shear (sets 0, 1)
    Pack(s, &ws);
    ProjectDistances(model, static_cast<int>(model.constraints.size()), ws.packed.data(),
                     ws.w.data(), dt2);
    if (!model.bend_stencils.empty()) ProjectBending(model, s, &ws, dt2);
    for (int it = 1; it < model.options.stretch_iterations; ++it) {
      ProjectDistances(model, 2, ws.packed.data(), ws.w.data(), dt2);
    }
    Unpack(ws, &s);
    ProjectTethers(model, &s, ws);
    if (collide) {
      if (MaxMoved2(s, ws) > rebuild2) BuildPairs(model, s, radius, &ws);
      ProjectPairs(model, &s, ws);
    }
    if (model.options.strain_limit > 0) {
      LimitStrain(model, static_cast<float>(1.0 + model.options.strain_limit), &s, ws.w.data());
    }
    for (int i = 0; i < n; ++i) {
      if (ws.w[i] == 0.0f) continue;
      ProjectTable(x[i], y[i], z[i], ws.px[i], ws.py[i], tdx, tdy, table_mu_s, table_mu_k);
    }
    VelocitiesFromPositions(ws, inv_dt, &s);
    if (collide) InelasticPairs(&s, ws);
  }
  PlasticFlow(model, &s);  // nothing without plastic isometric bending
  ++s.frame;
  CheckDivergence(model, s);
}

void PlasticFlow(const Model& model, State* s) {
  if (model.bend_stencils.empty() || !std::isfinite(model.bend_stencils[0].yield)) return;
  const BendStencilSet& interior = model.bend_stencils[0];
  if (s->bend_rest.empty()) s->bend_rest.assign(interior.size(), 0.0f);
  for (int c = 0, m = interior.size(); c < m; ++c) {
    PlasticBend(s->x.data(), s->y.data(), s->z.data(), interior.v.data() + 5 * c, interior.yield,
                s->bend_rest[c]);
  }
}

double GripperStrain(const Model& model, const State& state) {
  if (!state.holding(0) || !state.holding(1)) return 0.0;
  double rest = model.RestDistance(state.grasped[0], state.grasped[1]);
  return (state.Position(state.grasped[0]) - state.Position(state.grasped[1])).norm() / rest - 1.0;
}

double MaxStretchStrain(const Model& model, const State& state) {
  const ConstraintSet& set = model.constraints[0];
  double worst = -1.0;
  for (int c = 0; c < set.size(); ++c) {
    double len = (state.Position(set.a[c]) - state.Position(set.b[c])).norm();
    worst = std::max(worst, len / set.rest[c] - 1.0);
  }
  return worst;
}

std::string DivergenceReason(const Model& model, const State& s) {
  const double max2 = model.options.max_speed * model.options.max_speed;
  for (int i = 0; i < static_cast<int>(s.x.size()); ++i) {
    double v2 = double(s.vx[i]) * s.vx[i] + double(s.vy[i]) * s.vy[i] + double(s.vz[i]) * s.vz[i];
    bool finite = std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && std::isfinite(s.z[i]) &&
                  std::isfinite(v2);
    if (!finite || v2 > max2) {
      std::ostringstream m;
      m << "simulation diverged at frame " << s.frame << ": vertex " << i;
      if (!finite) {
        m << " is not finite";
      } else {
        m << " moves at " << std::sqrt(v2) << " m/s (limit SimOptions.max_speed = "
          << model.options.max_speed << ")";
      }
      return m.str();
    }
  }
  return "";
}

void CheckDivergence(const Model& model, const State& state) {
  std::string why = DivergenceReason(model, state);
  if (!why.empty()) throw ComputeError(why);
}

}  // namespace refold::sim
