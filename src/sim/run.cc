#include "sim/run.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/clock.h"
#include "core/error.h"
#include "sim/step.h"

namespace refold::sim {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Appends one frame of `s` with the given grasp record (hands NaN when not holding).
void AppendFrame(const State& s, Sequence* seq) {
  for (int i = 0; i < static_cast<int>(s.x.size()); ++i) {
    seq->positions.push_back(s.x[i]);
    seq->positions.push_back(s.y[i]);
    seq->positions.push_back(s.z[i]);
  }
  for (int h = 0; h < 2; ++h) {
    seq->grasped.push_back(static_cast<int16_t>(s.grasped[h]));
    for (int k = 0; k < 3; ++k) {
      seq->hands.push_back(s.holding(h) ? static_cast<float>(s.hands[h][k]) : kNaN);
      seq->motions.push_back(0.0f);
    }
  }
  seq->table.push_back(static_cast<float>(s.table.x()));
  seq->table.push_back(static_cast<float>(s.table.y()));
}

void SetLastMotion(const std::array<Eigen::Vector3d, 2>& motion, const State& s, Sequence* seq) {
  size_t f = seq->frames() - 1;
  for (int h = 0; h < 2; ++h) {
    for (int k = 0; k < 3; ++k) {
      seq->motions[6 * f + 3 * h + k] = s.holding(h) ? static_cast<float>(motion[h][k]) : 0.0f;
    }
  }
}

}  // namespace

void RunOptions::Validate() const {
  arc.Validate();
  if (!push.allFinite()) throw std::invalid_argument("RunOptions.push must be finite (m)");
  if (push_from < 0) throw std::invalid_argument("RunOptions.push_from must be >= 0");
  if (!(max_strain > 0) || !std::isfinite(max_strain)) {
    throw std::invalid_argument("RunOptions.max_strain must be finite and > 0");
  }
}

RunResult RunManipulation(const Model& model, const manip::Manipulation& m,
                          const RunOptions& options, State* state, Sequence* seq) {
  options.Validate();
  Stopwatch start;
  if (state->holding(0) || state->holding(1)) {
    throw std::invalid_argument("RunManipulation: the start state must not hold any vertex");
  }
  manip::Trajectory t = manip::PlanTrajectory(m, state->Positions(), options.arc);
  const int total = t.TotalFrames();
  const bool pushing = options.push_to > options.push_from;
  if (pushing && options.push_to > total) {
    std::ostringstream s;
    s << "RunOptions.push_to (" << options.push_to << ") exceeds the manipulation's " << total
      << " frames";
    throw std::invalid_argument(s.str());
  }
  const Eigen::Vector2d push_step =
      pushing ? Eigen::Vector2d(options.push / (options.push_to - options.push_from))
              : Eigen::Vector2d::Zero();

  // Simulate into a local sequence first, so a diverging run appends nothing.
  Sequence local;
  const size_t frames = static_cast<size_t>(total) + 1;  // reserved: no regrowth copies
  local.positions.reserve(frames * 3 * kVertices);
  local.grasped.reserve(frames * 2);
  local.hands.reserve(frames * 6);
  local.motions.reserve(frames * 6);
  local.table.reserve(frames * 2);
  for (int h = 0; h < t.hands; ++h) Grasp(model, state, h, t.grasp_vertex[h]);
  RunResult r;
  r.motion_frames = t.motion_frames;
  AppendFrame(*state, &local);  // the shared start frame, with this manipulation's grasps
  for (int f = 0; f < total; ++f) {
    if (f == t.motion_frames) {
      for (int h = 0; h < 2; ++h) Release(state, h);
    }
    SetLastMotion(t.motions[f], *state, &local);
    Eigen::Vector2d table = pushing && f >= options.push_from && f < options.push_to
                                ? push_step
                                : Eigen::Vector2d::Zero();
    StepFrame(model, state, t.motions[f], table);
    if (f < t.motion_frames) r.max_strain = std::max(r.max_strain, GripperStrain(model, *state));
    AppendFrame(*state, &local);
  }
  if (t.motion_frames == total) {  // no settle frames: release at the last frame
    for (int h = 0; h < 2; ++h) Release(state, h);
  }
  r.overstretched = r.max_strain > options.max_strain;
  r.wall_s = start.Seconds();
  std::ostringstream msg;
  msg << m.ToString() << ": " << t.motion_frames << " motion + " << t.settle_frames
      << " settle frames, max gripper strain " << r.max_strain;
  if (r.overstretched) msg << " (over the limit " << options.max_strain << ")";
  r.message = msg.str();

  if (seq == nullptr) return r;
  std::array<float, 6> row;
  auto a = m.ToArray();
  for (int k = 0; k < 6; ++k) row[k] = static_cast<float>(a[k]);
  local.manipulations.push_back(row);
  local.spans.push_back({0, total});
  AppendSequence(std::move(local), seq);
  return r;
}

void RunMotions(const Model& model, State* state,
                const std::vector<std::array<Eigen::Vector3d, 2>>& motions, int release,
                const std::function<Eigen::Vector2d(int)>& table_motion) {
  for (int k = 0; k < static_cast<int>(motions.size()); ++k) {
    if (k == release) {
      for (int h = 0; h < 2; ++h) Release(state, h);
    }
    StepFrame(model, state, motions[k],
              table_motion ? table_motion(k) : Eigen::Vector2d(Eigen::Vector2d::Zero()));
  }
  for (int h = 0; h < 2; ++h) Release(state, h);
}

}  // namespace refold::sim
