#include "correct/sim_planner.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <limits>
#include <optional>
#include <stdexcept>
#include <thread>

#include "core/error.h"
#include "core/metrics.h"
#include "core/normalize.h"
#include "core/stopwatch.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold::correct {
namespace {

// Scales v onto the ball of radius r (r <= 0: no bound).
template <int N>
Eigen::Matrix<double, N, 1> Clamp(const Eigen::Matrix<double, N, 1>& v, double r) {
  const double n = v.norm();
  return r > 0 && n > r ? Eigen::Matrix<double, N, 1>(v * (r / n)) : v;
}

// (outcome - goal) in normalized units, flattened to 3 n values.
Eigen::VectorXd Residual(const Points& outcome, const Points& goal) {
  Eigen::VectorXd r(3 * outcome.rows());
  for (int i = 0; i < outcome.rows(); ++i) {
    for (int k = 0; k < 3; ++k) r[3 * i + k] = (outcome(i, k) - goal(i, k)) * kNormScale;
  }
  return r;
}

}  // namespace

SimPlanner::SimPlanner(Model model, const OptimizerOptions& options, int settle_frames,
                       std::vector<double> friction_candidates)
    : options_(options), settle_frames_(settle_frames) {
  options_.Validate();
  if (settle_frames_ < 0) throw std::invalid_argument("SimPlanner: settle_frames must be >= 0");
  for (double mu : friction_candidates) {
    if (!(mu >= 0) || !std::isfinite(mu)) {
      throw std::invalid_argument("SimPlanner: friction candidates must be finite and >= 0");
    }
  }
  const Material material = model.material;
  const SimOptions sim = model.options;
  const double nominal = model.table_mu_k;
  models_.push_back(std::move(model));
  for (double mu : friction_candidates) {
    if (mu == nominal) continue;
    SimOptions o = sim;
    o.table_friction = mu;
    models_.push_back(BuildModel(material, o));
  }
  scores_.assign(models_.size(), 0.0);
  twins_.assign(models_.size(), std::nullopt);
}

void SimPlanner::Begin(const Points&, const Points&) {
  release_shift_ = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  scores_.assign(models_.size(), 0.0);
  active_ = 0;
  last_.reset();
  last_executed_ = 0;
  twins_.assign(models_.size(), std::nullopt);
  jacobian_.reset();
  jacobian_params_.clear();
  jacobians_ = 0;
  damping_ = kDamping;
  last_prediction_.reset();
  stall_.reset();
}

namespace {
// `mesh` at rest on `model`, holding the estimate's grasped vertices.
State AtRest(const Model& model, const ShapeEstimate& e) {
  State s = StateFromMesh(model, e.mesh);  // the estimate has no velocities
  for (int h = 0; h < 2; ++h) {
    if (e.grasped[h] >= 0) Grasp(model, &s, h, e.grasped[h]);
  }
  return s;
}
}  // namespace

Eigen::Vector2d SimPlanner::TableMotion(int frame) const {
  return table_motion_ ? table_motion_(frame) : Eigen::Vector2d::Zero();
}

State SimPlanner::Seeded(int c, const ShapeEstimate& now) const {
  State s = AtRest(models_[c], now);
  if (const auto& twin = twins_[c]) {
    s.vx = twin->vx;
    s.vy = twin->vy;
    s.vz = twin->vz;
  }
  return s;
}

void SimPlanner::Observe(const ShapeEstimate& now, const HandMotions& executed) {
  if (last_ && executed.size() > last_executed_) {
    // every model replays (its twin); without identification only the nominal one is used
    for (size_t c = 0; c < models_.size(); ++c) {
      State s = Seeded(static_cast<int>(c), *last_);
      try {
        for (size_t f = last_executed_; f < executed.size(); ++f) {
          StepFrame(models_[c], &s, executed[f], TableMotion(static_cast<int>(f)));
        }
        scores_[c] += NormalizedMse(s.Positions(), now.mesh);
        twins_[c] = std::move(s);
      } catch (const ComputeError&) {
        scores_[c] = std::numeric_limits<double>::infinity();  // a diverging model explains nothing
        twins_[c].reset();
      }
    }
    for (size_t c = 0; c < models_.size(); ++c) {
      if (scores_[c] < scores_[active_]) active_ = static_cast<int>(c);
    }
  }
  last_ = now;
  last_executed_ = executed.size();
}

Points SimPlanner::Rollout(const ShapeEstimate& now, const HandMotions& motions) const {
  const Model& model = models_[active_];
  State s = Seeded(active_, now);
  const int from = static_cast<int>(last_executed_);  // the frame `now` was observed at
  RunMotions(model, &s, motions, std::max(0, static_cast<int>(motions.size()) - settle_frames_),
             [&](int k) { return TableMotion(from + k); });
  return s.Positions();
}

std::vector<std::optional<Points>> SimPlanner::Rollouts(
    const ShapeEstimate& now, const std::vector<HandMotions>& plans) const {
  std::vector<std::optional<Points>> out(plans.size());
  auto run = [&](size_t first, size_t stride) {
    for (size_t k = first; k < plans.size(); k += stride) {
      try {
        out[k] = Rollout(now, plans[k]);
      } catch (const ComputeError&) {
        out[k].reset();
      }
    }
  };
  // each rollout is deterministic and owns its state (the step workspace is per thread), so
  // how they are spread over threads changes nothing but the time
  const size_t threads = std::min<size_t>(options_.rollout_threads, plans.size());
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(run, t, threads);
  run(0, std::max<size_t>(threads, 1));
  for (auto& t : pool) t.join();
  return out;
}

Points SimPlanner::PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) {
  last_prediction_ = Prediction{now.mesh, motions, active_, Rollout(now, motions)};
  return last_prediction_->outcome;
}

CorrectionSummary SimPlanner::Correct(const ShapeEstimate& now, const Points& goal,
                                      int free_frames, HandMotions* motions) {
  const Stopwatch wall;
  const std::clock_t cpu0 = std::clock();
  CorrectionSummary s;
  s.method = "sim";
  std::vector<std::pair<int, int>> params;  // (hand, axis) of each parameter
  for (int h = 0; h < 2 && free_frames > 0; ++h) {
    if (now.grasped[h] >= 0) params.push_back({h, 0}), params.push_back({h, 1});
  }
  const int nrelease = static_cast<int>(params.size());
  if (mid_course_) {  // axes 2, 3, 4: the mid-course offset's x, y, z
    for (int p = 0; p < nrelease; p += 2) {
      for (int a = 2; a < 5; ++a) params.push_back({params[p].first, a});
    }
  }
  const int np = static_cast<int>(params.size());
  const double bound = options_.max_release_shift / kNormScale;      // m, this correction
  const double total = options_.max_total_release_shift / kNormScale;  // m, the manipulation
  // theta (m) -> the motions with hand h's release point moved by theta, spread evenly, and
  // its path moved by the mid-course offsets
  auto shifted = [&](const Eigen::VectorXd& theta) {
    HandMotions m = *motions;
    for (int k = 0; k < free_frames; ++k) {
      // a sin-shaped mid-course offset: 0 now and at the release
      const double bump = std::sin(M_PI * (k + 1) / free_frames) - std::sin(M_PI * k / free_frames);
      for (int p = 0; p < np; ++p) {
        const auto [h, a] = params[p];
        if (a < 2) m[k][h][a] += theta[p] / free_frames;
        else m[k][h][a - 2] += theta[p] * bump;
      }
    }
    return m;
  };
  auto bounded = [&](Eigen::VectorXd theta) {
    for (int p = 0; p + 1 < nrelease; p += 2) {
      const int h = params[p].first;
      Eigen::Vector2d v = Clamp<2>(theta.segment<2>(p), bound);
      if (total > 0) v = Clamp<2>(release_shift_[h] + v, total) - release_shift_[h];
      theta.segment<2>(p) = v;
    }
    for (int p = nrelease; p + 2 < np; p += 3) {  // a mid-course offset, in the same ball
      theta.segment<3>(p) = Clamp<3>(theta.segment<3>(p), bound);
    }
    return theta;
  };
  // outcomes of each theta, side by side; nothing for a rollout that diverges
  auto outcomes = [&](const std::vector<Eigen::VectorXd>& thetas) {
    std::vector<HandMotions> plans;
    for (const auto& t : thetas) plans.push_back(shifted(t));
    s.rollouts += static_cast<int>(plans.size());
    return Rollouts(now, plans);
  };
  auto outcome = [&](const Eigen::VectorXd& theta) { return outcomes({theta})[0]; };
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(np);
  std::optional<Points> base;
  if (last_prediction_ && last_prediction_->model == active_ &&
      last_prediction_->motions == *motions && last_prediction_->mesh == now.mesh) {
    base = last_prediction_->outcome;  // the controller just predicted this plan
  } else {
    base = outcome(theta);
  }
  if (!base) throw ComputeError("SimPlanner: the rollout of the current plan diverged");
  // an outcome as it is compared with the goal, its loss and its residual
  auto framed = [&](const Points& o) { return InGoalFrame(o, goal, options_.goal_frame); };
  auto loss_of = [&](const Points& o) { return NormalizedMse(framed(o), goal); };
  auto residual_of = [&](const Points& o) { return Residual(framed(o), goal); };
  double loss = loss_of(*base);
  s.initial_loss = s.initial_mse = loss;
  if (options_.skip_stalled && stall_ && stall_->model == active_ && stall_->params == params &&
      loss <= (1 + kMinGain) * stall_->loss && 2 * free_frames > stall_->free_frames) {
    s.skipped = true;  // the same search would stall again
    s.final_loss = s.final_mse = loss;
    s.time_s = wall.Seconds();
    s.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    return s;
  }
  Eigen::VectorXd r = residual_of(*base);
  // the Jacobian of r: carried from the last correction when the parameters are the same
  bool fresh = false;
  auto recompute = [&]() {
    Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(r.size(), np);
    std::vector<Eigen::VectorXd> probes(np, theta);
    for (int p = 0; p < np; ++p) probes[p][p] += kStep;
    const auto probed = outcomes(probes);
    for (int p = 0; p < np; ++p) {
      if (probed[p]) jac.col(p) = (residual_of(*probed[p]) - r) / kStep;
    }
    jacobian_ = std::move(jac);
    jacobian_params_ = params;
    ++jacobians_;
    fresh = true;
  };
  const int steps = std::min(options_.max_iterations, kMaxSteps);  // one_step stops after one
  bool out_of_time = false;
  for (int it = 0; np > 0 && it < steps && loss >= options_.loss_threshold; ++it) {
    if (options_.OutOfTime(wall)) {
      out_of_time = true;
      break;
    }
    ++s.iterations;
    if (!jacobian_ || jacobian_params_ != params) recompute();
    const Eigen::MatrixXd& jac = *jacobian_;
    // Levenberg-Marquardt damping keeps the step sane where the Jacobian is nearly singular
    Eigen::MatrixXd a = jac.transpose() * jac;
    a.diagonal() += damping_ * a.diagonal() + Eigen::VectorXd::Constant(np, 1e-6);
    const Eigen::VectorXd delta = -a.ldlt().solve(jac.transpose() * r);
    const double before = loss;
    if ((bounded(theta + delta) - theta).norm() < 1e-9) break;  // the trust region is reached
    bool improved = false;
    // the full step, else half of it (one_step: the full step only, unless the Jacobian is
    // fresh); with threads to spare both are simulated at once
    std::vector<Eigen::VectorXd> cands = {bounded(theta + delta)};
    if (!options_.one_step || fresh) cands.push_back(bounded(theta + 0.5 * delta));
    std::vector<std::optional<Points>> tried;
    if (options_.rollout_threads > 1 && cands.size() > 1) tried = outcomes(cands);
    for (size_t k = 0; k < cands.size(); ++k) {
      const Eigen::VectorXd& cand = cands[k];
      const std::optional<Points> o = k < tried.size() ? tried[k] : outcome(cand);
      if (!o) continue;
      const double l = loss_of(*o);
      const bool taken = l < loss;
      // one_step learns from a failed step too, having no second try
      if (!taken && !options_.one_step) continue;
      // Broyden: make the Jacobian exact along the step just simulated
      const Eigen::VectorXd step = cand - theta, r_new = residual_of(*o);
      if (step.squaredNorm() > 0) {
        *jacobian_ += ((r_new - r) - *jacobian_ * step) * step.transpose() / step.squaredNorm();
      }
      if (taken) {
        theta = cand;
        base = o;
        r = r_new;
        loss = l;
        improved = true;
        break;
      }
    }
    if (options_.one_step) {
      // shorter steps after a failure; after two in a row the Jacobian is recomputed
      damping_ = improved ? kDamping : damping_ * 4;
      if (damping_ > kRecomputeDamping) {
        jacobian_.reset();
        damping_ = kDamping;
      }
      break;
    }
    if (improved) {
      fresh = false;
      if (loss > (1 - kMinGain) * before) break;  // diminishing returns
    } else if (!fresh) {
      jacobian_.reset();  // a carried or updated Jacobian that fails is recomputed once
    } else {
      break;
    }
  }
  // a search that ran its course without a real gain is not repeated from the same loss
  if (options_.skip_stalled && np > 0 && !out_of_time && loss > (1 - kMinGain) * s.initial_loss) {
    stall_ = Stall{active_, params, loss, free_frames};
  } else {
    stall_.reset();
  }
  *motions = shifted(theta);
  for (int p = 0; p + 1 < nrelease; p += 2) release_shift_[params[p].first] += theta.segment<2>(p);
  s.final_loss = s.final_mse = loss;
  s.converged = loss < options_.loss_threshold;
  s.time_s = wall.Seconds();
  s.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  return s;
}

}  // namespace refold::correct
