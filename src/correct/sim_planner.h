#pragma once
// A physics-model planner (our addition; a baseline for the learned predictor, docs/correction.md).
// It predicts by simulating the remaining motions from the estimated shape on the robot's own
// simulator: nominal material and friction, no disturbance, because the robot does not know
// what the world will do. It corrects with damped Gauss-Newton on the release-point shift (x, y
// per held hand; with ShapeMidCourse also a mid-course offset), whose Jacobian comes from
// forward differences, one rollout per parameter.
//
// Predictions start from the estimated positions with the velocities of the planner's own
// replay of the executed motions since the previous check (a twin of the world kept at the
// checks; at rest before the second check): a cloth caught mid-motion is not at rest, and
// starting it at rest made the model predict errors that were not there. Corrections carry
// their Jacobian from one check to the next and update it with Broyden's rank-one rule; forward
// differences recompute it only when a step fails or the held hands change (and, realtime,
// Prepare computes the first one at frame 0, before the robot moves, on every friction
// candidate; the first correction starts from the identified model's). With
// GaussNewtonOptions::skip_stalled, a correction that cannot lower the loss by kMinGain is not
// searched again until the predicted loss grows by kMinGain, the horizon halves, or the model or
// the held hands change. With GaussNewtonOptions::one_step a correction is a single step checked
// by a single rollout (a real-time iteration), whose damping adapts between corrections.
//
// It answers the question the learned predictor cannot: with a model whose predictions are
// good but not exact (it misses the slip and the push it is correcting), does the online cycle
// of paper §III-A beat no correction?
//
// With friction candidates it also identifies the cloth-table friction while the manipulation
// runs: at every check it replays the motions executed since the previous check from the
// previous estimate (at rest) on one model per candidate, adds each replay's NormalizedMse to
// the current estimate to that candidate's score, and predicts with the candidate of the
// lowest score so far (the nominal model until there is evidence; our addition). A candidate
// whose score passes kRuleOutRatio times the lowest is ruled out: it is no longer replayed and
// can no longer be chosen (its replays were most of a late check's time). With fabric
// candidates it identifies the cloth's fabric the same way, among models of other materials at
// the nominal friction, as a second channel with its own scores: there each replay is scored
// against the camera's points when the estimate has them (ShapeEstimate::observed: the mean
// squared distance of the points to the replay's nearest vertices), since an estimate fitted
// with the nominal model carries that model's fabric. A fabric other than the nominal one, once
// it wins its channel, is the model used; otherwise the friction channel's choice is.

#include <functional>
#include <optional>
#include <vector>

#include "correct/controller.h"
#include "sim/model.h"

namespace refold::correct {

/// refold's best measured pipeline around the simulator planner (`--pipeline best`,
/// docs/correction.md): the trigger, one Gauss-Newton step per correction, the cloth-table
/// friction identified online. The CLI's pipelines and the Python `Corrector` read them here.
struct BestPipeline {
  static constexpr double kThreshold = 0.001;
  static constexpr bool kOneStep = true;
  static constexpr bool kIdentifyFriction = true;
};

class SimPlanner : public Planner {
 public:
  /// `model`: the robot's simulator. `options`: the shared fields (loss_threshold,
  /// time_limit_s checked before each step, max_release_shift and max_total_release_shift in
  /// normalized units, as for NetPlanner) and `gauss_newton`; `adam` and `cem` are not read.
  /// `settle_frames`: the zero rows at the end of every `motions`.
  /// `friction_candidates` (empty: no identification): cloth-table friction coefficients to
  /// choose from; the nominal model's own coefficient is always one of them.
  /// `fabric_candidates` (empty: none): cloth materials to choose from, each at the nominal
  /// model's table friction (a material named as the nominal one's is skipped).
  SimPlanner(sim::Model model, const OptimizerOptions& options, int settle_frames,
             std::vector<double> friction_candidates = {},
             std::vector<sim::Material> fabric_candidates = {});
  void Begin(const Points& first_frame_mesh, const Points& goal) override;
  void Observe(const ShapeEstimate& now, const HandMotions& executed) override;
  /// "friction MU, fabric NAME" with identification (either kind), else empty.
  std::string Belief() const override;
  Points PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) override;
  CorrectionSummary Correct(const ShapeEstimate& now, const Points& goal, int free_frames,
                            HandMotions* motions) override;
  /// Computes the Jacobian at the current plan by forward differences (when none is carried)
  /// on every model, so that the first correction steps at once whichever friction the
  /// checks identify by then. Costs (1 + parameters) rollouts per friction candidate.
  void Prepare(const ShapeEstimate& now, const Points& goal, int free_frames,
               const HandMotions& motions) override;
  void Declined() override { release_shift_ = release_shift_before_; }

  /// A correction stops after a step that lowers its loss by less than this fraction.
  static constexpr double kMinGain = 0.1;
  /// Levenberg-Marquardt damping, relative to the diagonal of JᵀJ. With one_step it grows * 4
  /// after a step that did not lower the loss, for the next correction, and is back to kDamping
  /// after one that did; past kRecomputeDamping (two failures in a row) the Jacobian is
  /// recomputed.
  static constexpr double kDamping = 0.1, kRecomputeDamping = 1;
  /// Forward-difference step of the Jacobian, m.
  static constexpr double kStep = 0.005;
  /// The candidates of `--identify-friction`: a log-spaced grid around the nominal 0.3.
  static std::vector<double> DefaultFrictionCandidates() { return {0.04, 0.08, 0.15, 0.3, 0.6}; }
  /// A friction candidate whose summed replay error passes this many times the lowest is ruled
  /// out for the rest of the manipulation.
  static constexpr double kRuleOutRatio = 10;
  /// A friction candidate replaces the one in use only when its summed replay error is under
  /// this fraction of that one's.
  static constexpr double kSwitchRatio = 0.2;

  /// The table's XY motion over manipulation frame f (m), which the predictions and replays
  /// then apply: the world's disturbance, known in advance (`--oracle`, an upper bound of what
  /// identifying it could achieve; no robot knows this). Empty: the table stays still.
  void SetTableMotion(std::function<Eigen::Vector2d(int)> table_motion) {
    table_motion_ = std::move(table_motion);
  }

  /// Corrections also shape the path (`--mid-course`, our addition): per held hand, besides the
  /// release shift, an offset (x, y, z) that grows as sin(pi k / F) over the F free frames, so
  /// it is zero now and at the release. Its Jacobian costs 3 more rollouts per hand; the
  /// per-correction trust region bounds it too.
  void ShapeMidCourse(bool on) { mid_course_ = on; }

  /// The cloth-table friction the predictions use now.
  double friction() const { return models_[active_].table_mu_k; }
  /// The cloth material the predictions use now.
  const std::string& fabric() const { return models_[active_].material.name; }
  /// The friction of each candidate not ruled out (the nominal one first, then the friction
  /// candidates in the given order, then the fabric candidates').
  std::vector<double> candidates() const;
  /// The fabric presets for `--identify-fabric`: every named material but `nominal`'s, each at
  /// `nominal`'s table friction.
  static std::vector<sim::Material> FabricCandidates(const sim::Material& nominal);
  /// Forward-difference Jacobians computed this manipulation (the rest were Broyden updates).
  int jacobians() const { return jacobians_; }

 private:
  /// `now` on model `c`, moving with the velocities of that model's twin (at rest without one).
  sim::State Seeded(int c, const ShapeEstimate& now) const;
  /// The outcome of `motions` from `now` on the active model (PredictOutcome without its
  /// memory; safe to call from several threads at once).
  Points Rollout(const ShapeEstimate& now, const HandMotions& motions) const {
    return Rollout(active_, now, motions);
  }
  /// The same on model `c`.
  Points Rollout(int c, const ShapeEstimate& now, const HandMotions& motions) const;
  /// Rollout of each of `plans`, on up to options_.gauss_newton.rollout_threads threads; nothing for a plan
  /// whose rollout diverged.
  std::vector<std::optional<Points>> Rollouts(const ShapeEstimate& now,
                                              const std::vector<HandMotions>& plans) const;
  /// Runs job(0), ..., job(count - 1) on up to options_.gauss_newton.rollout_threads threads (jobs must
  /// not touch each other's data).
  void OnThreads(size_t count, const std::function<void(size_t)>& job) const;
  /// CPU seconds OnThreads' helper threads have used so far (a correction's cpu_s adds the
  /// share of its own rollouts to its thread's)
  mutable double helper_cpu_s_ = 0;
  /// The table's motion over manipulation frame `frame` in the predictions and replays (the
  /// known one; zero by default).
  Eigen::Vector2d TableMotion(int frame) const;

  class Search;    // one correction's parameters, plan and goal (sim_planner.cc)
  struct Iterate;  // a point of that search
  /// The outcomes of `thetas` (Rollouts of their plans), counted in `summary`.
  std::vector<std::optional<Points>> Outcomes(const ShapeEstimate& now, const Search& search,
                                              const std::vector<Eigen::VectorXd>& thetas,
                                              CorrectionSummary* summary) const;
  /// The search's start: the outcome of `plan` unchanged (the last prediction's when it was of
  /// this plan and estimate, else one rollout, counted in `summary`), its loss and residual.
  Iterate Unchanged(const ShapeEstimate& now, const Search& search, const HandMotions& plan,
                    CorrectionSummary* summary);
  /// Forward differences: column p is (residual of probed[p] - base) / kStep, zero where that
  /// probe diverged. `probed` holds search.size() outcomes, one per parameter stepped by kStep.
  static Eigen::MatrixXd ForwardDifferences(const Search& search, const Eigen::VectorXd& base,
                                            const std::optional<Points>* probed);
  /// The Jacobian of the residual at `at` by forward differences, one rollout per parameter.
  void RecomputeJacobian(const ShapeEstimate& now, const Search& search, const Iterate& at,
                         CorrectionSummary* summary);
  /// Tries the damped Gauss-Newton step `delta` from `*at`: the full step, and half of it
  /// unless one_step with a carried Jacobian (`fresh`: computed at this correction). Moves
  /// `*at` to the first that lowers the loss and returns whether one did. The Jacobian is
  /// Broyden-updated along the step taken (one_step: along a failed one too).
  bool Step(const ShapeEstimate& now, const Search& search, const Eigen::VectorXd& delta,
            bool fresh, Iterate* at, CorrectionSummary* summary);

  /// The two identifications' candidates (indices into models_, the nominal model 0 in both):
  /// the frictions, scored against the estimate, and the fabrics, against the observed points
  /// when the estimate has them (relative to each check's best replay).
  std::vector<int> friction_members_, fabric_members_;
  std::vector<double> fabric_scores_;  ///< the fabric channel's summed replay errors
  int active_friction_ = 0, active_fabric_ = 0;  ///< each channel's choice
  /// Adds one check's replay errors to the members' scores, switches the channel's choice to a
  /// clearly better candidate and rules out those far worse than it.
  void Identify(const std::vector<int>& members, const std::vector<double>& error,
                std::vector<double>* scores, int* active, bool relative = false);
  /// models_[0] is the nominal model; the rest differ from it in cloth-table friction or in
  /// material.
  std::vector<sim::Model> models_;
  /// Per model: the state its replay of the executed motions reached at the last check (its
  /// velocities seed the predictions); empty before the second check.
  std::vector<std::optional<sim::State>> twins_;
  std::vector<double> scores_;   ///< summed replay errors per model, this manipulation
  std::vector<bool> ruled_out_;  ///< per model: its score passed kRuleOutRatio times the lowest
  int active_ = 0;               ///< the model predictions use
  std::optional<ShapeEstimate> last_;  ///< the previous check's estimate
  size_t last_executed_ = 0;           ///< executed rows at the previous check
  std::function<Eigen::Vector2d(int)> table_motion_;  ///< per manipulation frame; empty: none
  bool mid_course_ = false;
  OptimizerOptions options_;
  int settle_frames_;
  /// The last correction's Jacobian (normalized residual per m of release shift or mid-course
  /// offset) and the (hand, axis) of its columns (axis 0-1: release shift, 2-4: offset).
  std::optional<Eigen::MatrixXd> jacobian_;
  std::vector<std::pair<int, int>> jacobian_params_;
  /// Per model, Prepare's Jacobians, until the first correction takes the identified model's
  /// (stepping with the nominal model's under slip makes the first realtime corrections small;
  /// recomputing it there costs 4-6 s while the old plan runs on). A Jacobian
  /// that corrections have stepped with is carried across friction changes: its Broyden
  /// updates came from rollouts of the identified model. Empty: none prepared.
  std::vector<std::optional<Eigen::MatrixXd>> prepared_;
  int jacobians_ = 0;
  double damping_ = kDamping;  ///< the next step's (adapted only with one_step)
  /// The last PredictOutcome: its estimate, motions and result (Correct starts from it).
  struct Prediction {
    Points mesh;
    HandMotions motions;
    int model = -1;
    Points outcome;
  };
  std::optional<Prediction> last_prediction_;
  /// The last correction, when it stalled (lowered the loss by less than kMinGain): its model,
  /// parameters, final loss and free frames (GaussNewtonOptions::skip_stalled reads it).
  struct Stall {
    int model = -1;
    std::vector<std::pair<int, int>> params;
    double loss = 0;
    int free_frames = 0;
  };
  std::optional<Stall> stall_;
  /// Release shift (m, xy per hand) of this manipulation's corrections so far.
  std::array<Eigen::Vector2d, 2> release_shift_ = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  std::array<Eigen::Vector2d, 2> release_shift_before_ = release_shift_;  ///< before the last Correct
};

}  // namespace refold::correct
