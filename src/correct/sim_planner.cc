#include "correct/sim_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "core/clock.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/normalize.h"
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
Eigen::VectorXd GoalResidual(const Points& outcome, const Points& goal) {
  Eigen::VectorXd r(3 * outcome.rows());
  for (int i = 0; i < outcome.rows(); ++i) {
    for (int k = 0; k < 3; ++k) r[3 * i + k] = (outcome(i, k) - goal(i, k)) * kNormScale;
  }
  return r;
}

}  // namespace

SimPlanner::SimPlanner(sim::Model model, const OptimizerOptions& options, int settle_frames,
                       std::vector<double> friction_candidates,
                       std::vector<sim::Material> fabric_candidates)
    : options_(options), settle_frames_(settle_frames) {
  options_.Validate();
  if (settle_frames_ < 0) throw std::invalid_argument("SimPlanner: settle_frames must be >= 0");
  for (double mu : friction_candidates) {
    if (!(mu >= 0) || !std::isfinite(mu)) {
      throw std::invalid_argument("SimPlanner: friction candidates must be finite and >= 0");
    }
  }
  const sim::Material material = model.material;
  const sim::SimOptions sim = model.options;
  const double nominal = model.table_mu_k;
  models_.push_back(std::move(model));
  for (double mu : friction_candidates) {
    if (mu == nominal) continue;
    sim::SimOptions o = sim;
    o.table_friction = mu;
    models_.push_back(sim::BuildModel(material, o));
  }
  for (size_t c = 0; c < models_.size(); ++c) friction_members_.push_back(static_cast<int>(c));
  for (const sim::Material& fabric : fabric_candidates) {
    if (fabric.name == material.name) continue;
    sim::SimOptions o = sim;
    o.table_friction = nominal;
    if (fabric_members_.empty()) fabric_members_.push_back(0);
    fabric_members_.push_back(static_cast<int>(models_.size()));
    models_.push_back(sim::BuildModel(fabric, o));
  }
  scores_.assign(models_.size(), 0.0);
  fabric_scores_.assign(models_.size(), 0.0);
  ruled_out_.assign(models_.size(), false);
  twins_.assign(models_.size(), std::nullopt);
}

void SimPlanner::Begin(const Points&, const Points&) {
  release_shift_ = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  scores_.assign(models_.size(), 0.0);
  fabric_scores_.assign(models_.size(), 0.0);
  ruled_out_.assign(models_.size(), false);
  active_ = active_friction_ = active_fabric_ = 0;
  last_.reset();
  last_executed_ = 0;
  twins_.assign(models_.size(), std::nullopt);
  jacobian_.reset();
  jacobian_params_.clear();
  prepared_.clear();
  jacobians_ = 0;
  damping_ = kDamping;
  last_prediction_.reset();
  stall_.reset();
}

namespace {
// Mean squared distance (normalized units, per coordinate, as NormalizedMse) from the observed
// points to their nearest vertices of `mesh`, over at most ~400 of them (an even stride): how
// well a candidate's replay explains what the camera saw, whatever the estimate made of it.
double PointsToMeshMse(const Points& observed, const Points& mesh) {
  const int n = static_cast<int>(observed.rows());
  const int stride = std::max(1, n / 400);
  double sum = 0;
  int count = 0;
  for (int i = 0; i < n; i += stride, ++count) {
    float best = std::numeric_limits<float>::infinity();
    for (int v = 0; v < mesh.rows(); ++v) {
      best = std::min(best, (mesh.row(v) - observed.row(i)).squaredNorm());
    }
    sum += best * kNormScale * kNormScale;
  }
  return sum / (3.0 * std::max(1, count));
}

// `mesh` at rest on `model`, holding the estimate's grasped vertices.
sim::State AtRest(const sim::Model& model, const ShapeEstimate& e) {
  sim::State s = sim::StateFromMesh(model, e.mesh);  // the estimate has no velocities
  for (int h = 0; h < 2; ++h) {
    if (e.grasped[h] >= 0) sim::Grasp(model, &s, h, e.grasped[h]);
  }
  return s;
}
}  // namespace

Eigen::Vector2d SimPlanner::TableMotion(int frame) const {
  return table_motion_ ? table_motion_(frame) : Eigen::Vector2d::Zero();
}

sim::State SimPlanner::Seeded(int c, const ShapeEstimate& now) const {
  sim::State s = AtRest(models_[c], now);
  if (const auto& twin = twins_[c]) {
    s.vx = twin->vx;
    s.vy = twin->vy;
    s.vz = twin->vz;
  }
  return s;
}

void SimPlanner::Observe(const ShapeEstimate& now, const HandMotions& executed) {
  if (last_ && executed.size() > last_executed_) {
    // every model replays (its twin); without identification only the nominal one is used.
    // The replays are independent (each writes only its own model's entries), so they share
    // the rollout threads like a correction's rollouts.
    const bool by_points = !fabric_members_.empty() && now.observed.rows() > 0;
    std::vector<double> mesh_error(models_.size(), 0.0), point_error(models_.size(), 0.0);
    auto replay = [&](size_t c) {
      if (ruled_out_[c]) return;
      sim::State s = Seeded(static_cast<int>(c), *last_);
      try {
        for (size_t f = last_executed_; f < executed.size(); ++f) {
          sim::StepFrame(models_[c], &s, executed[f], TableMotion(static_cast<int>(f)));
        }
        // in the goal's frame: the cloth frame leaves out how far the table carried the cloth
        const Points replay = InGoalFrame(s.Positions(), now.mesh, options_.goal_frame);
        mesh_error[c] = NormalizedMse(replay, now.mesh);
        // a fabric shows in the points more than in an estimate made with the nominal model
        if (by_points) point_error[c] = PointsToMeshMse(now.observed, replay);
        twins_[c] = std::move(s);
      } catch (const ComputeError&) {
        mesh_error[c] = point_error[c] = std::numeric_limits<double>::infinity();  // explains nothing
        twins_[c].reset();
      }
    };
    OnThreads(models_.size(), replay);
    Identify(friction_members_, mesh_error, &scores_, &active_friction_);
    if (!fabric_members_.empty()) {
      Identify(fabric_members_, by_points ? point_error : mesh_error, &fabric_scores_,
               &active_fabric_, by_points);
    }
    // a fabric other than the nominal one, once identified, wins over the friction channel
    active_ = active_fabric_ != 0 ? active_fabric_ : active_friction_;
  }
  // the next replays start from this mesh; its points are scored only at this check
  last_.emplace();
  last_->mesh = now.mesh;
  last_->grasped = now.grasped;
  last_->model_only = now.model_only;
  last_executed_ = executed.size();
}

void SimPlanner::Identify(const std::vector<int>& members, const std::vector<double>& error,
                          std::vector<double>* scores, int* active, bool relative) {
  std::vector<double>& score = *scores;
  // the points lie between the vertices of any mesh: that floor, common to every candidate,
  // would hide their differences from the ratio tests below, so a relative channel counts how
  // much worse than the best replay of the check each one explains the points
  double floor = 0;
  if (relative) {
    floor = std::numeric_limits<double>::infinity();
    for (int c : members) {
      if (!ruled_out_[c]) floor = std::min(floor, error[c]);
    }
  }
  for (int c : members) {
    if (!ruled_out_[c]) score[c] += std::isfinite(error[c]) ? error[c] - floor : error[c];
  }
  // a candidate takes over only when it explains the observations clearly better: a push
  // (the table carrying the cloth) fits every low friction a little better than the nominal
  // one, a slip fits its own friction by far (docs/correction.md, "Identifying the table's
  // friction online")
  int best = *active;
  for (int c : members) {
    if (!ruled_out_[c] && score[c] < score[best]) best = c;
  }
  if (score[best] < kSwitchRatio * score[*active]) *active = best;
  // an exact replay (a score of 0: the world is the robot's own simulator and nothing has
  // disturbed it yet) gives no scale to compare with; with two channels the nominal model
  // serves both and is not ruled out by either
  if (score[*active] > 0) {
    for (int c : members) {
      if (c == 0 && !fabric_members_.empty()) continue;
      if (score[c] > kRuleOutRatio * score[*active]) ruled_out_[c] = true;
    }
  }
}

std::string SimPlanner::Belief() const {
  if (models_.size() < 2) return {};
  std::ostringstream s;
  s << "friction " << friction() << ", fabric " << fabric();
  return s.str();
}

std::vector<sim::Material> SimPlanner::FabricCandidates(const sim::Material& nominal) {
  std::vector<sim::Material> out;
  for (const std::string& name : sim::Material::Names()) {
    if (name == nominal.name) continue;
    sim::Material m = sim::Material::Named(name);
    m.table_friction = nominal.table_friction;
    out.push_back(m);
  }
  return out;
}

std::vector<double> SimPlanner::candidates() const {
  std::vector<double> out;
  for (size_t c = 0; c < models_.size(); ++c) {
    if (!ruled_out_[c]) out.push_back(models_[c].table_mu_k);
  }
  return out;
}

Points SimPlanner::Rollout(int c, const ShapeEstimate& now, const HandMotions& motions) const {
  const sim::Model& model = models_[c];
  sim::State s = Seeded(c, now);
  const int from = static_cast<int>(last_executed_);  // the frame `now` was observed at
  sim::RunMotions(model, &s, motions,
                  std::max(0, static_cast<int>(motions.size()) - settle_frames_),
                  [&](int k) { return TableMotion(from + k); });
  return s.Positions();
}

std::vector<std::optional<Points>> SimPlanner::Rollouts(
    const ShapeEstimate& now, const std::vector<HandMotions>& plans) const {
  std::vector<std::optional<Points>> out(plans.size());
  OnThreads(plans.size(), [&](size_t k) {
    try {
      out[k] = Rollout(now, plans[k]);
    } catch (const ComputeError&) {
      out[k].reset();
    }
  });
  return out;
}

void SimPlanner::OnThreads(size_t count, const std::function<void(size_t)>& job) const {
  // each job is deterministic and owns its state (the step workspace is per thread), so how
  // they are spread over threads changes nothing but the time
  auto run = [&](size_t first, size_t stride) {
    for (size_t k = first; k < count; k += stride) job(k);
  };
  const size_t threads = std::min<size_t>(options_.gauss_newton.rollout_threads, count);
  std::vector<double> helper_cpu(threads, 0.0);  // each helper thread's CPU time, for cpu_s
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) {
    pool.emplace_back([&, t] {
      const double cpu0 = ThreadCpuSeconds();
      run(t, threads);
      helper_cpu[t] = ThreadCpuSeconds() - cpu0;
    });
  }
  run(0, std::max<size_t>(threads, 1));
  for (auto& t : pool) t.join();
  for (double c : helper_cpu) helper_cpu_s_ += c;
}

Points SimPlanner::PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) {
  last_prediction_ = Prediction{now.mesh, motions, active_, Rollout(now, motions)};
  return last_prediction_->outcome;
}

// The search of one correction: its parameters, the plan they rewrite and the goal it aims at.
// Per held hand: the release point's shift in x and y (axes 0, 1; spread evenly over the free
// frames) and, with mid-course shaping, an offset (x, y, z: axes 2-4) of its path that grows as
// sin(pi k / F); theta holds them in meters.
class SimPlanner::Search {
 public:
  /// `prior`: the manipulation's earlier release shifts (m, per hand), which
  /// options.max_total_release_shift bounds together with this correction's.
  Search(const ShapeEstimate& now, int free_frames, bool mid_course, const HandMotions& plan,
         const Points& goal, const OptimizerOptions& options,
         const std::array<Eigen::Vector2d, 2>& prior)
      : free_frames_(free_frames),
        plan_(plan),
        goal_(goal),
        goal_frame_(options.goal_frame),
        bound_(options.max_release_shift / kNormScale),
        total_(options.max_total_release_shift / kNormScale),
        prior_(prior) {
    for (int h = 0; h < 2 && free_frames > 0; ++h) {
      if (now.grasped[h] >= 0) params_.push_back({h, 0}), params_.push_back({h, 1});
    }
    nrelease_ = static_cast<int>(params_.size());
    if (mid_course) {
      for (int p = 0; p < nrelease_; p += 2) {
        for (int a = 2; a < 5; ++a) params_.push_back({params_[p].first, a});
      }
    }
  }

  const std::vector<std::pair<int, int>>& params() const { return params_; }
  int size() const { return static_cast<int>(params_.size()); }

  /// The plan with theta applied.
  HandMotions Plan(const Eigen::VectorXd& theta) const {
    HandMotions m = plan_;
    for (int k = 0; k < free_frames_; ++k) {
      // a sin-shaped mid-course offset: 0 now and at the release
      const double bump =
          std::sin(M_PI * (k + 1) / free_frames_) - std::sin(M_PI * k / free_frames_);
      for (int p = 0; p < size(); ++p) {
        const auto [h, a] = params_[p];
        if (a < 2) m[k][h][a] += theta[p] / free_frames_;
        else m[k][h][a - 2] += theta[p] * bump;
      }
    }
    return m;
  }

  /// theta inside the trust regions: each release shift in the per-correction ball and, added
  /// to the earlier shifts, in the manipulation's; each mid-course offset in the per-correction
  /// ball.
  Eigen::VectorXd Bounded(Eigen::VectorXd theta) const {
    for (int p = 0; p + 1 < nrelease_; p += 2) {
      const int h = params_[p].first;
      Eigen::Vector2d v = Clamp<2>(theta.segment<2>(p), bound_);
      if (total_ > 0) v = Clamp<2>(prior_[h] + v, total_) - prior_[h];
      theta.segment<2>(p) = v;
    }
    for (int p = nrelease_; p + 2 < size(); p += 3) {  // a mid-course offset
      theta.segment<3>(p) = Clamp<3>(theta.segment<3>(p), bound_);
    }
    return theta;
  }

  /// Adds theta's release shifts to `shift` (per hand, m).
  void AddReleaseShift(const Eigen::VectorXd& theta, std::array<Eigen::Vector2d, 2>* shift) const {
    for (int p = 0; p + 1 < nrelease_; p += 2) (*shift)[params_[p].first] += theta.segment<2>(p);
  }

  /// An outcome's loss and residual as it is compared with the goal.
  double Loss(const Points& outcome) const {
    return NormalizedMse(InGoalFrame(outcome, goal_, goal_frame_), goal_);
  }
  Eigen::VectorXd Residual(const Points& outcome) const {
    return GoalResidual(InGoalFrame(outcome, goal_, goal_frame_), goal_);
  }

 private:
  int free_frames_;
  HandMotions plan_;
  const Points& goal_;
  GoalFrame goal_frame_;
  double bound_, total_;  // trust regions, m: per correction and per manipulation (0: none)
  std::array<Eigen::Vector2d, 2> prior_;
  std::vector<std::pair<int, int>> params_;  // (hand, axis)
  int nrelease_ = 0;                         // the release shifts come first
};

// A point of the search: its parameters, outcome, residual to the goal and loss.
struct SimPlanner::Iterate {
  Eigen::VectorXd theta;
  Points outcome;
  Eigen::VectorXd residual;
  double loss = 0;
};

std::vector<std::optional<Points>> SimPlanner::Outcomes(const ShapeEstimate& now,
                                                        const Search& search,
                                                        const std::vector<Eigen::VectorXd>& thetas,
                                                        CorrectionSummary* summary) const {
  std::vector<HandMotions> plans;
  for (const auto& t : thetas) plans.push_back(search.Plan(t));
  summary->rollouts += static_cast<int>(plans.size());
  return Rollouts(now, plans);
}

Eigen::MatrixXd SimPlanner::ForwardDifferences(const Search& search, const Eigen::VectorXd& base,
                                               const std::optional<Points>* probed) {
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(base.size(), search.size());
  for (int p = 0; p < search.size(); ++p) {
    if (probed[p]) jac.col(p) = (search.Residual(*probed[p]) - base) / kStep;
  }
  return jac;
}

void SimPlanner::RecomputeJacobian(const ShapeEstimate& now, const Search& search,
                                   const Iterate& at, CorrectionSummary* summary) {
  const int np = search.size();
  std::vector<Eigen::VectorXd> probes(np, at.theta);
  for (int p = 0; p < np; ++p) probes[p][p] += kStep;
  const auto probed = Outcomes(now, search, probes, summary);
  jacobian_ = ForwardDifferences(search, at.residual, probed.data());
  jacobian_params_ = search.params();
  ++jacobians_;
}

bool SimPlanner::Step(const ShapeEstimate& now, const Search& search, const Eigen::VectorXd& delta,
                      bool fresh, Iterate* at, CorrectionSummary* summary) {
  // the full step, else half of it (one_step: the full step only, unless the Jacobian is
  // fresh); with threads to spare both are simulated at once
  std::vector<Eigen::VectorXd> cands = {search.Bounded(at->theta + delta)};
  if (!options_.gauss_newton.one_step || fresh) cands.push_back(search.Bounded(at->theta + 0.5 * delta));
  std::vector<std::optional<Points>> tried;
  if (options_.gauss_newton.rollout_threads > 1 && cands.size() > 1) tried = Outcomes(now, search, cands, summary);
  for (size_t k = 0; k < cands.size(); ++k) {
    const Eigen::VectorXd& cand = cands[k];
    const std::optional<Points> o =
        k < tried.size() ? tried[k] : Outcomes(now, search, {cand}, summary)[0];
    if (!o) continue;
    const double l = search.Loss(*o);
    const bool taken = l < at->loss;
    // one_step learns from a failed step too, having no second try
    if (!taken && !options_.gauss_newton.one_step) continue;
    // Broyden: make the Jacobian exact along the step just simulated
    const Eigen::VectorXd step = cand - at->theta, r_new = search.Residual(*o);
    if (step.squaredNorm() > 0) {
      *jacobian_ += ((r_new - at->residual) - *jacobian_ * step) * step.transpose() /
                    step.squaredNorm();
    }
    if (taken) {
      *at = Iterate{cand, *o, r_new, l};
      return true;
    }
  }
  return false;
}

SimPlanner::Iterate SimPlanner::Unchanged(const ShapeEstimate& now, const Search& search,
                                          const HandMotions& plan, CorrectionSummary* summary) {
  Iterate at{Eigen::VectorXd::Zero(search.size()), {}, {}, 0};
  if (last_prediction_ && last_prediction_->model == active_ && last_prediction_->motions == plan &&
      last_prediction_->mesh == now.mesh) {
    at.outcome = last_prediction_->outcome;  // the controller just predicted this plan
  } else {
    std::optional<Points> base = Outcomes(now, search, {at.theta}, summary)[0];
    if (!base) throw ComputeError("SimPlanner: the rollout of the current plan diverged");
    at.outcome = std::move(*base);
  }
  at.loss = search.Loss(at.outcome);
  at.residual = search.Residual(at.outcome);
  return at;
}

void SimPlanner::Prepare(const ShapeEstimate& now, const Points& goal, int free_frames,
                         const HandMotions& motions) {
  const Search search(now, free_frames, mid_course_, motions, goal, options_, release_shift_);
  if (search.size() == 0 || (jacobian_ && jacobian_params_ == search.params())) return;
  // per model (not ruled out), its base rollout then one probe per parameter, all on the
  // threads; the active model's base is the last prediction's
  const int np = search.size(), stride = np + 1;
  std::vector<std::optional<Points>> out(models_.size() * stride);
  CorrectionSummary unused;
  out[active_ * stride] = Unchanged(now, search, motions, &unused).outcome;
  OnThreads(out.size(), [&](size_t k) {
    const int c = static_cast<int>(k) / stride, p = static_cast<int>(k) % stride - 1;
    if (ruled_out_[c] || (c == active_ && p < 0)) return;
    Eigen::VectorXd theta = Eigen::VectorXd::Zero(np);
    if (p >= 0) theta[p] = kStep;
    try {
      out[k] = Rollout(c, now, search.Plan(theta));
    } catch (const ComputeError&) {
      out[k].reset();  // that model gets no Jacobian; a correction on it computes one
    }
  });
  prepared_.assign(models_.size(), std::nullopt);
  for (size_t c = 0; c < models_.size(); ++c) {
    if (!out[c * stride]) continue;
    const Eigen::VectorXd base = search.Residual(*out[c * stride]);
    prepared_[c] = ForwardDifferences(search, base, &out[c * stride + 1]);
    ++jacobians_;
  }
  jacobian_ = prepared_[active_];
  jacobian_params_ = search.params();
}

CorrectionSummary SimPlanner::Correct(const ShapeEstimate& now, const Points& goal,
                                      int free_frames, HandMotions* motions) {
  release_shift_before_ = release_shift_;
  const Stopwatch wall;
  const double cpu0 = ThreadCpuSeconds() + helper_cpu_s_;
  CorrectionSummary s;
  s.method = "sim";
  auto finish = [&](double loss) {
    s.final_loss = s.final_mse = loss;
    s.converged = loss < options_.loss_threshold;
    s.time_s = wall.Seconds();
    s.cpu_s = ThreadCpuSeconds() + helper_cpu_s_ - cpu0;
    return s;
  };
  const Search search(now, free_frames, mid_course_, *motions, goal, options_, release_shift_);
  const int np = search.size();
  Iterate at = Unchanged(now, search, *motions, &s);
  s.initial_loss = s.initial_mse = at.loss;
  if (options_.gauss_newton.skip_stalled && stall_ && stall_->model == active_ &&
      stall_->params == search.params() && at.loss <= (1 + kMinGain) * stall_->loss &&
      2 * free_frames > stall_->free_frames) {
    s.skipped = true;  // the same search would stall again
    return finish(at.loss);
  }
  if (!prepared_.empty()) {  // the first correction after Prepare: see prepared_
    jacobian_ = prepared_[active_];
    prepared_.clear();
  }
  const int steps = options_.gauss_newton.max_iterations;  // one_step stops after one
  bool out_of_time = false;
  bool fresh = false;  // the Jacobian was computed at this correction and not yet stepped on
  for (int it = 0; np > 0 && it < steps && at.loss >= options_.loss_threshold; ++it) {
    if (options_.OutOfTime(wall)) {
      out_of_time = true;
      break;
    }
    ++s.iterations;
    // the Jacobian: carried from the last correction when the parameters are the same
    if (!jacobian_ || jacobian_params_ != search.params()) {
      RecomputeJacobian(now, search, at, &s);
      fresh = true;
    }
    const Eigen::MatrixXd& jac = *jacobian_;
    // Levenberg-Marquardt damping keeps the step sane where the Jacobian is nearly singular
    Eigen::MatrixXd a = jac.transpose() * jac;
    a.diagonal() += damping_ * a.diagonal() + Eigen::VectorXd::Constant(np, 1e-6);
    const Eigen::VectorXd delta = -a.ldlt().solve(jac.transpose() * at.residual);
    const double before = at.loss;
    if ((search.Bounded(at.theta + delta) - at.theta).norm() < 1e-9) break;  // the trust region is reached
    const bool improved = Step(now, search, delta, fresh, &at, &s);
    if (options_.gauss_newton.one_step) {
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
      if (at.loss > (1 - kMinGain) * before) break;  // diminishing returns
    } else if (!fresh) {
      jacobian_.reset();  // a carried or updated Jacobian that fails is recomputed once
    } else {
      break;
    }
  }
  // a search that ran its course without a real gain is not repeated from the same loss
  if (options_.gauss_newton.skip_stalled && np > 0 && !out_of_time && at.loss > (1 - kMinGain) * s.initial_loss) {
    stall_ = Stall{active_, search.params(), at.loss, free_frames};
  } else {
    stall_.reset();
  }
  *motions = search.Plan(at.theta);
  search.AddReleaseShift(at.theta, &release_shift_);
  return finish(at.loss);
}

}  // namespace refold::correct
