#pragma once
// The online estimation-prediction-correction cycle (paper §III-A, §VII-F). The controller runs
// a manipulation frame by frame in the simulator (sim StepFrame): the grippers grasp at the
// start, follow the per-frame motions, release after the last motion frame and the cloth settles
// for 40 frames (the frame convention of sim RunManipulation). Every `check_interval` frames
// while the hands still move it estimates the shape, predicts the outcome of the remaining
// motions and, when NormalizedMse(prediction, goal) > threshold, rewrites the remaining motions.
//
// The estimator and the predictor/optimizer are interfaces, so tests use fakes, the `sim`
// estimate path needs no VtM model and the `rgbd` path plugs in perception + VtM + tracker.

#include <Eigen/Dense>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/clock.h"
#include "core/grid.h"
#include "correct/optimize.h"
#include "correct/scenario.h"
#include "correct/sensor.h"
#include "manip/manipulation.h"
#include "predict/predictor.h"
#include "sim/model.h"
#include "sim/state.h"

namespace refold::correct {

using predict::HandMotions;

/// One shape estimate: the mesh (world frame, meters) and the vertex each hand holds in the
/// estimate's labeling (-1: none).
struct ShapeEstimate {
  Points mesh;
  std::array<int, 2> grasped = {-1, -1};
  /// the estimator gave its model's shape back unchanged: its fit to the observation was refused
  /// or nothing was in view (ModelTrackingEstimator); the other estimators never set it
  bool model_only = false;
  /// The camera's points of the cloth (world) the estimate was fitted to; empty when the
  /// estimator saw no points (the simulator's mesh) or does not keep them. SimPlanner's fabric
  /// identification scores its candidates against them.
  Points observed;
};

/// Function (a) of Fig. 1.
class Estimator {
 public:
  virtual ~Estimator() = default;
  /// Called once before a manipulation with the known start mesh (world).
  virtual void Begin(const Points& start_mesh) {}
  /// Called before each Estimate with every motion the robot has executed since the
  /// manipulation began (one row per frame): estimators that track the cloth with a model of
  /// the robot's own motions (ModelTrackingEstimator) look here.
  virtual void Executed(const HandMotions& executed) {}
  /// The shape the sensor's observation shows.
  virtual ShapeEstimate Estimate(const Observation& seen) = 0;
};

/// Functions (b) and (d) of Fig. 1, in world units: the caller passes world meshes and world
/// per-frame motions (meters); implementations convert to their own frame.
class Planner {
 public:
  virtual ~Planner() = default;
  /// Called once before a manipulation with the mesh at its first frame (fixes the frame) and
  /// the goal.
  virtual void Begin(const Points& first_frame_mesh, const Points& goal) {}
  /// Called at every check, before PredictOutcome, with the estimate and every motion the
  /// robot has executed since the manipulation began (one row per frame). Planners that learn
  /// about the world while it runs (SimPlanner's friction identification) look here.
  virtual void Observe(const ShapeEstimate& now, const HandMotions& executed) {}
  /// What the planner believes about the world after the last Observe, for the check log
  /// (SimPlanner: the friction and fabric it predicts with); empty when it learns nothing.
  virtual std::string Belief() const { return {}; }
  /// Predicted final shape (world) after `motions` (the remaining frames, settle included).
  virtual Points PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) = 0;
  /// Rewrites the first `free_frames` rows of `motions` to bring the outcome to `goal`.
  virtual CorrectionSummary Correct(const ShapeEstimate& now, const Points& goal,
                                    int free_frames, HandMotions* motions) = 0;
  /// Called with realtime at the first check (frame 0) when it did not correct: the robot has
  /// not started moving, so work done here costs the world nothing. Planners precompute what
  /// later corrections would otherwise compute while the world runs on (SimPlanner: the
  /// Jacobian). Arguments as for Correct; `motions` stay as they are.
  virtual void Prepare(const ShapeEstimate& now, const Points& goal, int free_frames,
                       const HandMotions& motions) {}
  /// Called when the controller's gate (ControllerOptions::min_predicted_gain) kept the old
  /// plan after the last Correct: planners that count what corrections moved (the
  /// whole-manipulation trust region) take that correction back.
  virtual void Declined() {}
};

/// The `sim` estimate path: the mesh of a MeshSensor as it is, and the hands' grasps (the
/// paper's isolated trajectory-correction experiment).
class SimEstimator : public Estimator {
 public:
  ShapeEstimate Estimate(const Observation& seen) override;
};

/// The predictor and optimizer of predict/ and optimize.h, in the manipulation's normalized
/// frame (ManipulationFrame of the first frame's mesh). Its raw predictions; calibration.h
/// removes their own error.
class NetPlanner : public Planner {
 public:
  NetPlanner(const predict::Predictor* predictor, const OptimizerOptions& options);
  void Begin(const Points& first_frame_mesh, const Points& goal) override;
  Points PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) override;
  CorrectionSummary Correct(const ShapeEstimate& now, const Points& goal, int free_frames,
                            HandMotions* motions) override;
  void Declined() override { release_shift_ = release_shift_before_; }
  const OptimizerOptions& options() const { return options_; }

 private:
  const predict::Predictor* predictor_;
  OptimizerOptions options_;
  NormFrame frame_;
  /// How far this manipulation's corrections have moved each release point so far (normalized
  /// units): OptimizerOptions::max_total_release_shift bounds it.
  std::array<std::array<double, 3>, 2> release_shift_{};
  std::array<std::array<double, 3>, 2> release_shift_before_{};  ///< before the last Correct
};

struct ControllerOptions {
  int check_interval = 10;    ///< frames between checks (paper §VII-G)
  double threshold = 0.003;   ///< trigger: NormalizedMse(prediction, goal) above this
  /// where predictions are compared with the goal (core/metrics.h; docs/conventions.md, "Goal
  /// frame"); the optimizer's loss must use the same (FoldOptions::SetGoalFrame sets both)
  GoalFrame goal_frame = GoalFrame::kCloth;
  bool correct = true;        ///< false: estimate and predict only (the "no correction" runs)
  /// false: the world waits while a correction is computed. true: the old trajectory keeps
  /// running for ceil(t / frame time) frames, then the new one takes over; t is the check's
  /// wall time: its estimate's, prediction's and correction's (docs/correction.md: how the two
  /// are spliced). The next check starts check_interval frames after this one or, when this one
  /// took longer, as soon as it is done, whether it corrected or not. The check at frame 0 is
  /// the exception: the robot has not started moving, so it starts when that check is done (and
  /// the planner's Prepare with it).
  bool realtime = false;
  /// Realtime only, a diagnostic: a check's wall time counts as t / realtime_speedup, as on a
  /// computer that many times as fast (it separates the clock's share of realtime's gap from
  /// the planner's). 1: this computer.
  double realtime_speedup = 1.0;
  /// Realtime only: a cost model in place of the measured times, so that a realtime run gives
  /// the same result on any machine, loaded or not. With check_cost_s >= 0 every check (its
  /// estimate and prediction) keeps the robot's computer busy check_cost_s seconds, and a check
  /// that corrects correction_cost_s more; -1: the check's measured time.
  double check_cost_s = -1;
  double correction_cost_s = 0;
  /// The gate (our addition): a correction's new plan is kept only when the planner predicts
  /// it lowers the trigger's measure (predicted_mse) by at least this fraction; otherwise the
  /// old plan stands (CheckRecord::gated). It costs one more prediction per correction. < 0:
  /// no gate, every correction that ran is applied.
  double min_predicted_gain = -1;
  manip::ArcOptions arc;  ///< plan of the initial trajectory (speed, settle frames)
  /// Frames whose meshes are kept for pictures (besides every check): every `keep_every`-th.
  int keep_every = 0;
  /// Diagnostic (slow): after each correction, simulate the rest of the manipulation from the
  /// current state with the old and with the new motions (same world, disturbance included)
  /// and record both true outcome errors, so a log shows whether each correction helped. The
  /// new motions are audited as if they applied at once (with `realtime` they start later); a
  /// correction the gate turned down is audited with the plan it proposed.
  bool audit = false;
  void Validate() const;
};

/// What happened at one check.
struct CheckRecord {
  int frame = 0;                 ///< manipulation frame (0 = start)
  double predicted_mse = 0;      ///< NormalizedMse(prediction, goal) before any correction
  bool triggered = false;        ///< predicted_mse > threshold
  bool corrected = false;        ///< a correction ran
  /// triggered, but the planner declined to search again (CorrectionSummary::skipped)
  bool skipped = false;
  /// with the gate: predicted_mse of the corrected plan; without: the MSE part of the
  /// optimizer's loss at its result (normalized)
  double predicted_mse_after = 0;
  /// the correction ran, but the gate kept the old plan (its predicted gain was too small)
  bool gated = false;
  double correction_s = 0;       ///< wall time of the correction
  double correction_cpu_s = 0;   ///< its threads' CPU time (CorrectionSummary::cpu_s)
  int correction_iterations = 0;
  int correction_rollouts = 0;   ///< trajectories the correction simulated or predicted
  int late_frames = 0;           ///< realtime: frames the old trajectory ran meanwhile
  /// realtime: frames the check took (ceil(wall time / frame time); 0 at frame 0, where the
  /// robot waits); the next check waits for them
  int busy_frames = 0;
  double prepare_s = 0;          ///< realtime, frame 0: wall time of Planner::Prepare
  /// wall times, s: the estimate and the prediction (with the planner's Observe); and the
  /// simulated sensor's (rendering the camera frame), which a real camera does for free, so
  /// realtime does not count it
  double estimate_s = 0, predict_s = 0, sensor_s = 0;
  /// mean vertex distance of the estimate to the world's mesh, cloth lengths
  double estimate_error = 0;
  bool estimate_model_only = false;  ///< ShapeEstimate::model_only of this check's estimate
  std::string belief;            ///< Planner::Belief after this check's Observe
  /// audit: MeanVertexError (cloth lengths) to the goal of the rest of the manipulation run
  /// open loop with the old and with the corrected motions (-1: not audited).
  double audit_error_old = -1, audit_error_new = -1;
};

struct FoldResult {
  Points start;                  ///< start mesh (world)
  Points outcome;                ///< final (settled) mesh, world
  int motion_frames = 0, total_frames = 0;
  std::vector<CheckRecord> checks;
  std::vector<std::pair<int, Points>> snapshots;  ///< (frame, mesh) at checks and keep_every
  HandMotions executed;          ///< the per-frame world motions that ran
  std::vector<Eigen::Vector2d> table;  ///< table XY offset after each frame (size total_frames)
  std::array<int, 2> grasp_vertex = {-1, -1};
  double wall_s = 0;
  int corrections() const;
  int skipped() const;  ///< checks whose correction the planner declined
  int gated() const;    ///< checks whose correction the gate turned down
  std::vector<double> correction_times() const;
  std::vector<double> correction_cpu_times() const;
};

/// A check's prediction (RunFold's at every check; `refold correct`'s for a robot's own loop):
/// the planner's predicted outcome (world) of the `remaining` motions (settle rows included),
/// its NormalizedMse to the goal in `frame`, and whether that is above `threshold`.
struct CheckPrediction {
  Points outcome;
  double mse = 0;
  bool triggered = false;
};
CheckPrediction PredictCheck(Planner& planner, const ShapeEstimate& now,
                             const HandMotions& remaining, const Points& goal, double threshold,
                             GoalFrame frame);

/// A check's correction: the planner rewrites the first `free_frames` rows of `remaining`;
/// the rows after them (settle frames) and the hands that hold nothing (`active` false) are
/// set back to zero, whatever the planner wrote there.
struct CheckCorrection {
  CorrectionSummary summary;
  HandMotions motions;  ///< the corrected remaining motions (unchanged when summary.skipped)
};
CheckCorrection CorrectCheck(Planner& planner, const ShapeEstimate& now, const Points& goal,
                             const HandMotions& remaining, int free_frames,
                             const std::array<bool, 2>& active);

/// One check as a robot's own loop makes it (`refold correct`, the Python Corrector): the
/// prediction of the `remaining` motions (settle rows included; the first `free_frames` may
/// change) and, when it triggers or `force` is set, the correction.
struct CheckResult {
  CheckPrediction prediction;
  double predict_s = 0;         ///< wall time of the prediction
  bool correction_ran = false;  ///< the trigger fired or `force` was set
  CorrectionSummary correction; ///< when correction_ran
  bool corrected = false;       ///< the correction ran and changed the plan (not skipped)
  HandMotions motions;          ///< the remaining motions to run: corrected, or as given
};
CheckResult RunCheck(Planner& planner, const ShapeEstimate& now, const HandMotions& remaining,
                     int free_frames, const Points& goal, double threshold, GoalFrame frame,
                     bool force);

/// Throws InputError, naming `what`, the frame and the hand, where `remaining` moves a hand
/// that `grasped` (called `grasped_name` in the message) says holds nothing (-1).
void CheckIdleHandsStill(const HandMotions& remaining, const std::array<int, 2>& grasped,
                         const std::string& what, const std::string& grasped_name);

/// Runs manipulation `m` from `start` (world mesh, at rest) on `model` with the disturbance and
/// the online cycle: at each check the sensor observes the world, the estimator estimates the
/// shape from that observation and the planner predicts and corrects. The three are used
/// together or not at all (all null: the run is open-loop). The checks' times (and with
/// `realtime`, how many frames the world runs on meanwhile) are read on `clock`: the wall
/// clock on a robot and in the experiments, a SimulatedClock in tests.
FoldResult RunFold(const sim::Model& model, const Points& start, const manip::Manipulation& m,
                   const Points& goal, const Disturbance& disturbance,
                   const ControllerOptions& options, Sensor* sensor, Estimator* estimator,
                   Planner* planner, const Clock& clock = WallClock());

/// `manip_frame` per disturbance for the trajectory: the disturbance of `scenario` (push frames
/// from the plan's motion frame count). Convenience for callers that hold a scenario name.
Disturbance DisturbanceFor(Scenario scenario, const manip::Manipulation& m, const Points& start,
                           const manip::ArcOptions& arc, const ScenarioOptions& options = {});

}  // namespace refold::correct
