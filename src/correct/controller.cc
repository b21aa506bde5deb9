#include "correct/controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/clock.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/normalize.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold::correct {
namespace {

HandMotions Scaled(const HandMotions& m, double s) {
  HandMotions out(m.size());
  for (size_t f = 0; f < m.size(); ++f) {
    for (int h = 0; h < 2; ++h) out[f][h] = m[f][h] * s;
  }
  return out;
}

}  // namespace

void ControllerOptions::Validate() const {
  arc.Validate();
  if (check_interval < 1) throw std::invalid_argument("ControllerOptions.check_interval must be >= 1");
  if (!(threshold > 0) || !std::isfinite(threshold)) {
    throw std::invalid_argument("ControllerOptions.threshold must be finite and > 0");
  }
  if (keep_every < 0) throw std::invalid_argument("ControllerOptions.keep_every must be >= 0");
  if (!(realtime_speedup > 0) || !std::isfinite(realtime_speedup)) {
    throw std::invalid_argument("ControllerOptions.realtime_speedup must be finite and > 0");
  }
  if (!(check_cost_s == -1 || (check_cost_s >= 0 && std::isfinite(check_cost_s)))) {
    throw std::invalid_argument("ControllerOptions.check_cost_s must be -1 (measured) or finite and >= 0");
  }
  if (!(correction_cost_s >= 0) || !std::isfinite(correction_cost_s)) {
    throw std::invalid_argument("ControllerOptions.correction_cost_s must be finite and >= 0");
  }
  if (correction_cost_s > 0 && check_cost_s < 0) {
    throw std::invalid_argument("ControllerOptions.correction_cost_s needs a check_cost_s >= 0");
  }
  if (!(min_predicted_gain < 1) || !std::isfinite(min_predicted_gain)) {
    throw std::invalid_argument("ControllerOptions.min_predicted_gain must be finite and < 1");
  }
  if (check_cost_s >= 0 && realtime_speedup != 1.0) {
    throw std::invalid_argument("ControllerOptions: check_cost_s replaces the measured times that "
                                "realtime_speedup divides; give one of them");
  }
}

namespace {
// How many of `checks` have `flag` set.
int CountChecks(const std::vector<CheckRecord>& checks, bool CheckRecord::*flag) {
  int n = 0;
  for (const auto& c : checks) n += c.*flag;
  return n;
}
}  // namespace

int FoldResult::corrections() const { return CountChecks(checks, &CheckRecord::corrected); }
int FoldResult::skipped() const { return CountChecks(checks, &CheckRecord::skipped); }
int FoldResult::gated() const { return CountChecks(checks, &CheckRecord::gated); }

std::vector<double> FoldResult::correction_times() const {
  std::vector<double> t;
  for (const auto& c : checks) {
    if (c.corrected) t.push_back(c.correction_s);
  }
  return t;
}

std::vector<double> FoldResult::correction_cpu_times() const {
  std::vector<double> t;
  for (const auto& c : checks) {
    if (c.corrected) t.push_back(c.correction_cpu_s);
  }
  return t;
}

ShapeEstimate SimEstimator::Estimate(const Observation& seen) {
  if (seen.mesh.rows() == 0) {
    throw std::invalid_argument(
        "SimEstimator: the observation has no mesh (it needs a MeshSensor)");
  }
  ShapeEstimate e;
  e.mesh = seen.mesh;
  for (int h = 0; h < 2; ++h) e.grasped[h] = seen.hands[h].grasped;
  return e;
}

NetPlanner::NetPlanner(const predict::Predictor* predictor, const OptimizerOptions& options)
    : predictor_(predictor), options_(options) {
  if (predictor_ == nullptr) throw std::invalid_argument("NetPlanner: no predictor");
  options_.Validate();
}

void NetPlanner::Begin(const Points& first_frame_mesh, const Points& /*goal*/) {
  frame_ = ManipulationFrame(first_frame_mesh);
  release_shift_ = {};
}

Points NetPlanner::PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) {
  auto shape = predict::ShapeInput(frame_.ToNormalized(now.mesh), now.grasped, predictor_->dtype());
  auto m = predict::MotionInput(Scaled(motions, kNormScale), 0, predictor_->dtype());
  return frame_.ToWorld(predict::TensorToPoints(predictor_->Final(shape, m)[0]));
}

CorrectionSummary NetPlanner::Correct(const ShapeEstimate& now, const Points& goal,
                                      int free_frames, HandMotions* motions) {
  TrajectoryProblem p;
  const auto dtype = predictor_->dtype();
  p.shape = predict::ShapeInput(frame_.ToNormalized(now.mesh), now.grasped, dtype);
  p.goal = predict::PointsToTensor(frame_.ToNormalized(goal), dtype);
  p.motions = predict::MotionInput(Scaled(*motions, kNormScale), 0, dtype);
  p.free_frames = free_frames;
  p.hand_active = {now.grasped[0] >= 0, now.grasped[1] >= 0};
  p.prior_release_shift = release_shift_;
  release_shift_before_ = release_shift_;
  const auto before = p.motions.to(torch::kFloat64);
  CorrectionSummary s = OptimizeTrajectory(*predictor_, &p, options_);
  auto m = p.motions.to(torch::kFloat64).contiguous();
  // the release points moved by the sum of the changes (normalized units)
  auto moved = (m - before).sum(1)[0];
  for (int h = 0; h < 2; ++h) {
    for (int k = 0; k < 3; ++k) release_shift_[h][k] += moved[3 * h + k].item<double>();
  }
  auto a = m.accessor<double, 3>();
  for (size_t f = 0; f < motions->size(); ++f) {
    for (int h = 0; h < 2; ++h) {
      for (int k = 0; k < 3; ++k) (*motions)[f][h][k] = a[0][f][3 * h + k] / kNormScale;
    }
  }
  return s;
}

Disturbance DisturbanceFor(Scenario scenario, const manip::Manipulation& m, const Points& start,
                           const manip::ArcOptions& arc, const ScenarioOptions& options) {
  manip::Trajectory t = manip::PlanTrajectory(m, start, arc);
  return MakeDisturbance(scenario, m, t.motion_frames, options);
}

CheckPrediction PredictCheck(Planner& planner, const ShapeEstimate& now,
                             const HandMotions& remaining, const Points& goal, double threshold,
                             GoalFrame frame) {
  CheckPrediction p;
  p.outcome = planner.PredictOutcome(now, remaining);
  p.mse = NormalizedMse(InGoalFrame(p.outcome, goal, frame), goal);
  p.triggered = p.mse > threshold;
  return p;
}

CheckCorrection CorrectCheck(Planner& planner, const ShapeEstimate& now, const Points& goal,
                             const HandMotions& remaining, int free_frames,
                             const std::array<bool, 2>& active) {
  CheckCorrection c;
  c.motions = remaining;
  c.summary = planner.Correct(now, goal, free_frames, &c.motions);
  if (c.summary.skipped) {  // the plan stands, whatever the planner wrote
    c.motions = remaining;
    return c;
  }
  for (size_t k = 0; k < c.motions.size(); ++k) {  // settle frames and idle hands stay zero
    for (int h = 0; h < 2; ++h) {
      if (!active[h] || static_cast<int>(k) >= free_frames) c.motions[k][h].setZero();
    }
  }
  return c;
}

CheckResult RunCheck(Planner& planner, const ShapeEstimate& now, const HandMotions& remaining,
                     int free_frames, const Points& goal, double threshold, GoalFrame frame,
                     bool force) {
  CheckResult r;
  const Stopwatch predicting;
  r.prediction = PredictCheck(planner, now, remaining, goal, threshold, frame);
  r.predict_s = predicting.Seconds();
  r.motions = remaining;
  if (!r.prediction.triggered && !force) return r;
  const std::array<bool, 2> active = {now.grasped[0] >= 0, now.grasped[1] >= 0};
  CheckCorrection c = CorrectCheck(planner, now, goal, remaining, free_frames, active);
  r.correction_ran = true;
  r.correction = c.summary;
  r.corrected = !c.summary.skipped;
  r.motions = std::move(c.motions);
  return r;
}

void CheckIdleHandsStill(const HandMotions& remaining, const std::array<int, 2>& grasped,
                         const std::string& what, const std::string& grasped_name) {
  for (size_t f = 0; f < remaining.size(); ++f) {
    for (int h = 0; h < 2; ++h) {
      if (grasped[h] < 0 && !remaining[f][h].isZero()) {
        throw InputError(what + ": frame " + std::to_string(f) + " moves hand " +
                         std::to_string(h) + ", which " + grasped_name + " says holds nothing");
      }
    }
  }
}

namespace {

// The stages a check runs, and what they need of the run.
struct Cycle {
  Sensor* sensor;
  Estimator* estimator;
  Planner* planner;
  const ControllerOptions& options;
  const Points& goal;
  const Clock& clock;
};

// One check at frame `f` of `motion_frames`: the sensor observes the world `s`, the estimator
// estimates, the planner predicts and, when that triggers, corrects the remaining `motions`
// (the corrected ones go to *fresh). `open_loop_error` scores a plan for the audit.
template <class OpenLoopError>
CheckRecord RunCheck(const Cycle& cycle, const sim::Model& model, const sim::State& s, int f,
                     int motion_frames, const HandMotions& motions, const HandMotions& executed,
                     const std::array<bool, 2>& active, const OpenLoopError& open_loop_error,
                     HandMotions* fresh) {
  const ControllerOptions& options = cycle.options;
  CheckRecord c;
  c.frame = f;
  const Stopwatch ts(cycle.clock);
  const Observation seen = cycle.sensor->Observe(model, s);
  c.sensor_s = ts.Seconds();
  const Stopwatch te(cycle.clock);
  cycle.estimator->Executed(executed);
  const ShapeEstimate est = cycle.estimator->Estimate(seen);
  c.estimate_s = te.Seconds();
  c.estimate_error = MeanVertexError(s.Positions(), est.mesh);
  c.estimate_model_only = est.model_only;
  HandMotions remaining(motions.begin() + f, motions.end());
  const Stopwatch tp(cycle.clock);
  cycle.planner->Observe(est, executed);
  c.belief = cycle.planner->Belief();
  const CheckPrediction p = PredictCheck(*cycle.planner, est, remaining, cycle.goal,
                                         options.threshold, options.goal_frame);
  c.predict_s = tp.Seconds();
  c.predicted_mse = p.mse;
  c.predicted_mse_after = c.predicted_mse;
  c.triggered = p.triggered;
  if (c.triggered && options.correct) {
    const Stopwatch tc(cycle.clock);
    CheckCorrection cc =
        CorrectCheck(*cycle.planner, est, cycle.goal, remaining, motion_frames - f, active);
    const CorrectionSummary& cs = cc.summary;
    if (!cs.skipped && options.min_predicted_gain >= 0) {
      const CheckPrediction after = PredictCheck(*cycle.planner, est, cc.motions, cycle.goal,
                                                 options.threshold, options.goal_frame);
      c.predicted_mse_after = after.mse;
      c.gated = after.mse > (1 - options.min_predicted_gain) * c.predicted_mse;
      if (c.gated) cycle.planner->Declined();
    }
    c.correction_s = tc.Seconds();  // the gate's prediction included: the robot waits for it
    if (cs.skipped) {
      c.skipped = true;  // the plan stands; nothing was searched
    } else {
      c.correction_iterations = cs.iterations;
      c.correction_rollouts = cs.rollouts;
      c.correction_cpu_s = cs.cpu_s;
      if (options.audit) {  // a gated correction: what its plan would have done
        c.audit_error_old = open_loop_error(remaining);
        c.audit_error_new = open_loop_error(cc.motions);
      }
      if (!c.gated) {
        c.corrected = true;
        if (options.min_predicted_gain < 0) c.predicted_mse_after = cs.final_mse;
        *fresh = std::move(cc.motions);
      }
    }
  }
  // realtime: the world ran on through the whole check (estimate, prediction and
  // correction); before the first frame the robot waits for its plan, as any robot does
  if (options.realtime && f > 0) {
    const double busy_s =
        options.check_cost_s >= 0
            ? options.check_cost_s + (c.corrected || c.gated ? options.correction_cost_s : 0.0)
            : (c.estimate_s + c.predict_s + c.correction_s) / options.realtime_speedup;
    c.busy_frames = static_cast<int>(std::ceil(busy_s / options.arc.frame_time));
  }
  if (options.realtime && options.correct && f == 0 && !c.corrected) {
    const Stopwatch tr(cycle.clock);
    cycle.planner->Prepare(est, cycle.goal, motion_frames - f, remaining);
    c.prepare_s = tr.Seconds();
  }
  return c;
}

// Realtime: a correction computed at frame `from` that takes over at frame `apply_at`.
struct PendingCorrection {
  bool waiting = false;
  int from = 0, apply_at = 0;
  HandMotions motions;  ///< the corrected motions from frame `from` on
};

// Frames [from, apply_at) ran the old motions; the new ones take over from apply_at and keep
// the new release point by spreading the difference over the motion frames left.
void Splice(const PendingCorrection& p, int motion_frames, const std::array<bool, 2>& active,
            HandMotions* motions) {
  const int left = motion_frames - p.apply_at;
  if (left <= 0) return;
  std::array<Eigen::Vector3d, 2> deficit = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (int k = p.from; k < p.apply_at; ++k) {
    for (int h = 0; h < 2; ++h) deficit[h] += p.motions[k - p.from][h] - (*motions)[k][h];
  }
  for (int k = p.apply_at; k < motion_frames; ++k) {
    for (int h = 0; h < 2; ++h) {
      (*motions)[k][h] = active[h]
                             ? Eigen::Vector3d(p.motions[k - p.from][h] + deficit[h] / left)
                             : Eigen::Vector3d::Zero();
    }
  }
}

}  // namespace

FoldResult RunFold(const sim::Model& model, const Points& start, const manip::Manipulation& m,
                   const Points& goal, const Disturbance& disturbance,
                   const ControllerOptions& options, Sensor* sensor, Estimator* estimator,
                   Planner* planner, const Clock& clock) {
  options.Validate();
  CheckGridMesh(start, "start mesh");
  CheckGridMesh(goal, "goal mesh");
  const Stopwatch wall(clock);
  manip::Trajectory t = manip::PlanTrajectory(m, start, options.arc);
  const int mf = t.motion_frames, total = t.TotalFrames();
  HandMotions motions = t.motions;
  FoldResult r;
  r.start = start;
  r.motion_frames = mf;
  r.total_frames = total;
  r.grasp_vertex = t.grasp_vertex;
  sim::State s = sim::StateFromMesh(model, start);
  for (int h = 0; h < t.hands; ++h) sim::Grasp(model, &s, h, t.grasp_vertex[h]);
  const bool checking = sensor != nullptr && estimator != nullptr && planner != nullptr;
  if (!checking && (sensor != nullptr || estimator != nullptr || planner != nullptr)) {
    throw std::invalid_argument("RunFold: a sensor, an estimator and a planner, or none of them");
  }
  if (checking) {
    sensor->Begin();
    estimator->Begin(start);
    planner->Begin(start, goal);
  }
  const Cycle cycle{sensor, estimator, planner, options, goal, clock};
  const std::array<bool, 2> active = {t.hands >= 1, t.hands >= 2};
  PendingCorrection pending;
  int next_check = 0;  // check_interval after the last check or, realtime, once it is done
  for (int f = 0; f < total; ++f) {
    if (f == mf) {
      for (int h = 0; h < 2; ++h) sim::Release(&s, h);
    }
    if (pending.waiting && f == pending.apply_at) {
      Splice(pending, mf, active, &motions);
      pending.waiting = false;
    }
    if (checking && f < mf && f == next_check) {
      // audit: the outcome error of running `rest` (the motions from f) open loop from now
      auto open_loop_error = [&](const HandMotions& rest) {
        sim::State now = s;
        sim::RunMotions(model, &now, rest, mf - f,
                        [&](int k) { return disturbance.TableMotion(f + k); });
        return MeanVertexError(InGoalFrame(now.Positions(), goal, options.goal_frame), goal);
      };
      HandMotions fresh;
      CheckRecord c = RunCheck(cycle, model, s, f, mf, motions, r.executed, active,
                               open_loop_error, &fresh);
      if (c.corrected && c.busy_frames == 0) {
        std::copy(fresh.begin(), fresh.end(), motions.begin() + f);
      } else if (c.corrected) {  // the new motions take over when the check is done
        pending = {true, f, std::min(f + c.busy_frames, mf), std::move(fresh)};
        c.late_frames = pending.apply_at - f;
      }
      next_check = f + std::max(options.check_interval, c.busy_frames);
      r.checks.push_back(c);
      r.snapshots.emplace_back(f, s.Positions());
    } else if (options.keep_every > 0 && f % options.keep_every == 0) {
      r.snapshots.emplace_back(f, s.Positions());
    }
    sim::StepFrame(model, &s, motions[f], disturbance.TableMotion(f));
    r.executed.push_back(motions[f]);
    r.table.push_back(s.table);
  }
  if (mf == total) {
    for (int h = 0; h < 2; ++h) sim::Release(&s, h);
  }
  r.outcome = s.Positions();
  r.snapshots.emplace_back(total, r.outcome);
  r.wall_s = wall.Seconds();
  return r;
}

}  // namespace refold::correct
