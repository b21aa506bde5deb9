#pragma once
// Trajectory optimization through the shape-transition net (paper §VI, eq. 4-6).
//
// Everything here is in the manipulation's normalized frame (DESIGN.md): the current shape s_i
// with its grasp flags [1, 1024, 5], the goal s* [1024, 3] and the remaining motions
// Δm_{i:n-1} [1, T, 6] (hand 0 xyz, hand 1 xyz per frame), whose last T - free_frames rows are
// the release frame and the 40 settle frames and stay zero, as do the columns of a hand that
// holds nothing. n (and so T) is fixed: only the values of the free rows change.
//
// Two optimizers, compared side by side in docs/correction.md:
//   kAdam  the paper's: back-propagate L = MSE(s*, ŝ_n) + w len(m) to every free motion value and
//          step with Adam until L < loss_threshold or max_iterations (one rollout + backward per
//          iteration, batch 1);
//   kCem   the cross-entropy method over a low-dimensional correction of the remaining
//          trajectory (per held hand: a shift of the release point spread evenly over the free
//          frames, and a sin-shaped mid-course offset that leaves the release point alone),
//          `population` candidates per batched forward rollout.

#include <torch/torch.h>

#include <array>
#include <string>

#include "core/clock.h"
#include "core/metrics.h"
#include "predict/predictor.h"

namespace refold::correct {

enum class Method { kAdam, kCem };
/// "adam" or "cem"; InputError otherwise.
Method ParseMethod(const std::string& name);
std::string ToString(Method m);

/// Adam on every free motion value (the paper's optimizer).
struct AdamOptions {
  /// Iteration cap: one rollout + backward per iteration, batch 1.
  int max_iterations = 40;
  /// Step size, normalized units per frame (a frame moves a hand about 0.008 units, so one
  /// step changes a 100-frame path end by at most 0.05 units ~ 9 mm).
  double learning_rate = 5e-4;
  double beta1 = 0.9, beta2 = 0.999, epsilon = 1e-8;
  /// Throws std::invalid_argument naming the field ("AdamOptions.learning_rate ...").
  void Validate() const;
  /// Calls v(name, field, one-line doc) for each field: the one description that the logs
  /// and the report settings are written from.
  template <class V>
  void Describe(V&& v) {
    v("max_iterations", max_iterations, "iteration cap");
    v("learning_rate", learning_rate, "step size, normalized units per frame");
    v("beta1", beta1, "first-moment decay");
    v("beta2", beta2, "second-moment decay");
    v("epsilon", epsilon, "denominator floor");
  }
};

/// The cross-entropy method over a low-dimensional correction (see the file comment).
struct CemOptions {
  int population = 48;  ///< candidates per batched rollout
  int elites = 8;       ///< candidates kept to refit the distribution
  int iterations = 6;   ///< generations
  /// Initial standard deviations of the release-point shift and of the mid-course offset
  /// (normalized units; sigma_mid 0: no mid-course offset, only the release points move).
  double sigma_end = 0.10;
  double sigma_mid = 0.05;
  double smoothing = 0.2;  ///< weight of the old distribution in each update
  /// Throws std::invalid_argument naming the field ("CemOptions.sigma_mid ...").
  void Validate() const;
  template <class V>
  void Describe(V&& v) {
    v("population", population, "candidates per rollout");
    v("elites", elites, "candidates kept");
    v("iterations", iterations, "generations");
    v("sigma_end", sigma_end, "initial std of the release-point shift, normalized units");
    v("sigma_mid", sigma_mid, "initial std of the mid-course offset (0: none)");
    v("smoothing", smoothing, "weight of the old distribution per update");
  }
};

/// Gauss-Newton on the release points through the robot's simulator (SimPlanner,
/// correct/sim_planner.h).
struct GaussNewtonOptions {
  /// Step cap per correction (each step: a Jacobian by forward differences, or the carried
  /// one, and one or two rollouts to check it).
  int max_iterations = 5;
  /// Rollouts that do not depend on each other (the Jacobian's columns, the full and the half
  /// step, the friction candidates' replays at each check) run side by side on this many
  /// threads (`--rollout-threads`). The results are the same for any count; with 2 or more the
  /// half step is simulated alongside the full one even when the full one is taken. 1: one
  /// after another.
  int rollout_threads = 1;
  /// `--skip-stalled`: a correction that lowered the loss by less than 10 % is not searched
  /// again until the loss grows 10 %, the horizon halves, or the model or the held hands change
  /// (sim_planner.h). Off by default: on the Table IV runs it halved the corrections but raised
  /// every scenario's error (docs/correction.md).
  bool skip_stalled = false;
  /// `--one-step` (our addition): a correction takes one Gauss-Newton step and checks it with
  /// one rollout, a real-time iteration in the sense of nonlinear MPC (Diehl et al. 2005): the
  /// next check continues where it stopped. A step that fails is not retried at half length
  /// (unless its Jacobian is fresh); the next correction's step is damped more instead. A
  /// correction then costs one rollout with a carried Jacobian, and one or two more than the
  /// parameters with a fresh one.
  bool one_step = false;
  /// Throws std::invalid_argument naming the field ("GaussNewtonOptions.rollout_threads ...").
  void Validate() const;
  template <class V>
  void Describe(V&& v) {
    v("max_iterations", max_iterations, "step cap per correction");
    v("rollout_threads", rollout_threads, "threads for independent rollouts");
    v("skip_stalled", skip_stalled, "do not search again after a stalled correction");
    v("one_step", one_step, "one checked step per correction");
  }
};

/// The options every trajectory optimizer shares, and each solver's own: NetPlanner's
/// OptimizeTrajectory reads `adam` or `cem` (by `method`), SimPlanner reads `gauss_newton`.
struct OptimizerOptions {
  Method method = Method::kAdam;  ///< NetPlanner's solver
  /// w of eq. 4, per normalized unit of trajectory length. A whole fold's trajectory is 1-3
  /// normalized units, so w len ~ 1e-4: it breaks ties toward short paths without pulling the
  /// outcome away from the goal (the trigger threshold is 3e-3).
  double length_weight = 5e-5;
  /// Stop when L falls below this: half the trigger threshold (0.003), so a corrected trajectory
  /// does not trigger again at the next check unless the world changes.
  double loss_threshold = 0.0015;
  /// where the predicted outcome is compared with the goal in the loss (core/metrics.h)
  GoalFrame goal_frame = GoalFrame::kCloth;
  /// Trust region (our addition): one correction may move each hand's release point by at most
  /// this much (normalized units; 0.2 ~ 3.4 cm, about the push scenario's 3 cm), however far
  /// the predictor says the goal is. Without it an inaccurate predictor's gradient rewrote
  /// whole trajectories (outcome errors of 0.5-1.7 cloth lengths). 0: no limit (the paper).
  double max_release_shift = 0.2;
  /// Trust region over the whole manipulation (our addition): all corrections together may
  /// move each hand's release point at most this far from the initial plan (normalized units;
  /// 0: no limit). Without it the per-correction bound still adds up over ~15 checks.
  double max_total_release_shift = 0;
  /// Wall-clock cap for one correction, seconds (0: none; `--time-limit`). Checked between
  /// iterations, so one iteration may run past it.
  double time_limit_s = 0;
  AdamOptions adam;
  CemOptions cem;
  GaussNewtonOptions gauss_newton;
  /// Whether a correction started at `started` has used up time_limit_s.
  bool OutOfTime(const Stopwatch& started) const {
    return time_limit_s > 0 && started.Seconds() > time_limit_s;
  }
  /// Throws std::invalid_argument naming the field ("OptimizerOptions.length_weight ...", or
  /// the solver's own struct).
  void Validate() const;
  /// The shared fields (the solvers' own through their Describe).
  template <class V>
  void Describe(V&& v) {
    v("length_weight", length_weight, "w of eq. 4, per normalized unit of path length");
    v("loss_threshold", loss_threshold, "stop below this loss");
    v("max_release_shift", max_release_shift, "trust region per correction, normalized units");
    v("max_total_release_shift", max_total_release_shift,
      "trust region per manipulation, normalized units (0: none)");
    v("time_limit_s", time_limit_s, "wall-clock cap per correction, s (0: none)");
  }
};

/// One correction problem (see the file comment).
struct TrajectoryProblem {
  torch::Tensor shape;    ///< [1, 1024, 5] s_i in the manipulation frame + grasp flags
  torch::Tensor goal;     ///< [1024, 3] s* in the same frame
  torch::Tensor motions;  ///< [1, T, 6] Δm_{i:n-1}; rewritten by OptimizeTrajectory
  int free_frames = 0;    ///< rows [0, free_frames) may change
  std::array<bool, 2> hand_active = {true, false};  ///< hands that hold a vertex
  /// Release-point shift (normalized units, per hand) that earlier corrections of this
  /// manipulation made; counted against OptimizerOptions::max_total_release_shift.
  std::array<std::array<double, 3>, 2> prior_release_shift{};
};

struct CorrectionSummary {
  std::string method;
  int iterations = 0;          ///< Adam steps or CEM generations run
  int rollouts = 0;            ///< candidate trajectories evaluated
  double initial_loss = 0;     ///< L of the input trajectory
  double final_loss = 0;       ///< L of the returned trajectory (the best seen)
  double initial_mse = 0;      ///< MSE(s*, ŝ_n) parts of the two
  double final_mse = 0;
  double time_s = 0;           ///< wall-clock seconds
  /// CPU seconds of the correction's threads (the wall time inflates on a loaded machine)
  double cpu_s = 0;
  bool converged = false;      ///< final_loss < loss_threshold
  /// The planner declined to search (SimPlanner: the last correction found no better plan and
  /// the prediction has not moved away from it since); the motions are unchanged.
  bool skipped = false;
  std::string message;
};

/// Eq. 4 per candidate: MSE over the 1024 x 3 coordinates of outcome [B, 1024, 3] against
/// goal [1024, 3], plus w times eq. 5 on motions [B, T, 6] (mean over the `hands` held of the
/// summed per-frame motion norms; a smoothed norm sqrt(|x|^2 + 1e-12) so the gradient is defined
/// at zero motion). In the cloth goal frame each outcome is first moved in XY onto the goal's
/// XY bounding-box centre (OutcomeInGoalFrame); `frame` defaults to the world, eq. 4 as
/// written. Returns [B].
torch::Tensor TrajectoryLoss(const torch::Tensor& outcome, const torch::Tensor& motions,
                             const torch::Tensor& goal, double length_weight, int hands,
                             GoalFrame frame = GoalFrame::kWorld);

/// InGoalFrame (core/metrics.h) for a batch of outcomes [B, 1024, 3] against goal [1024, 3];
/// differentiable (the gradient of the bounding-box centre reaches the extreme vertices).
torch::Tensor OutcomeInGoalFrame(const torch::Tensor& outcome, const torch::Tensor& goal,
                                 GoalFrame frame);

/// [1, T, 6] mask: 1 on the free rows of the active hands, 0 elsewhere.
torch::Tensor FreeMask(const TrajectoryProblem& problem);

/// Minimizes eq. 4 over the free motions of `problem` (rewritten in place with the best
/// trajectory found; left unchanged when the input already scores under the threshold).
/// InputError on malformed tensors.
CorrectionSummary OptimizeTrajectory(const predict::Predictor& predictor,
                                     TrajectoryProblem* problem,
                                     const OptimizerOptions& options = {});

}  // namespace refold::correct
