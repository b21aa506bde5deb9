#pragma once
// One fold end to end, as `refold fold`, `refold eval correction` and `refold demo` run it:
// models from a MODELS_DIR, the scenario's simulator model and disturbance (the world), the
// estimator and planner of choice, the controller of correct/, and the run's log JSON
// (its pictures: fold_pictures.h).

#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>

#include "correct/calibration.h"
#include "correct/controller.h"
#include "correct/rgbd_estimator.h"
#include "correct/tracking_estimator.h"
#include "estimate/vtm.h"
#include "predict/predictor.h"
#include "sim/model.h"

namespace refold::eval {

/// MODELS_DIR/predictor and (when `need_vtm`) MODELS_DIR/vtm. Throws InputError naming the
/// missing folder and the command that makes it.
struct Models {
  std::unique_ptr<predict::Predictor> predictor;
  std::unique_ptr<estimate::VtmModel> vtm;
  static Models Load(const std::string& dir, bool need_vtm);
};

/// The repository's committed compact models (SOURCE_DIR/models).
std::string DefaultModelsDir();

/// kSim: the simulator's own mesh; kRgbd: perception + VtM + tracker (the paper's path);
/// kRgbdModel: perception + the robot's simulator fitted to the points (correct/tracking_estimator.h).
enum class EstimateKind { kSim, kRgbd, kRgbdModel };
/// The predictor and optimizer of the checks: the learned predictor (NetPlanner, the paper) or
/// the robot's own simulator (SimPlanner, a baseline; correct/sim_planner.h).
enum class PlannerKind { kNet, kSim };
/// "net" or "sim"; InputError otherwise.
PlannerKind ParsePlannerKind(const std::string& name);
std::string ToString(PlannerKind k);
/// "sim", "rgbd" or "rgbd-model"; InputError otherwise.
EstimateKind ParseEstimateKind(const std::string& name);
std::string ToString(EstimateKind k);

struct FoldOptions {
  correct::Scenario scenario = correct::Scenario::kNone;
  correct::ScenarioOptions scenario_options;
  EstimateKind estimate = EstimateKind::kSim;
  PlannerKind planner = PlannerKind::kNet;
  correct::ControllerOptions controller;
  correct::OptimizerOptions optimizer;
  correct::Calibration calibration = correct::Calibration::kOff;  ///< CalibratedPlanner's (calibration.h; off = paper)
  /// SimPlanner identifies the cloth-table friction online (correct/sim_planner.h); needs kSim.
  bool identify_friction = false;
  /// SimPlanner also identifies the cloth's fabric online among the material presets
  /// (correct/sim_planner.h, FabricCandidates); needs kSim.
  bool identify_fabric = false;
  /// SimPlanner's corrections also shape the path mid-course (correct/sim_planner.h); needs kSim.
  bool mid_course = false;
  /// SimPlanner's model is the world's: the scenario's friction and table motion, known in
  /// advance (a diagnostic upper bound, no robot's knowledge); needs kSim, excludes
  /// identify_friction.
  bool oracle = false;
  uint64_t rgbd_seed = 0;        ///< sensor-noise seed of the rgbd path
  /// rgbd-model: a check's fit to the points is taken only when it lowers the anchors'
  /// residual to under this fraction of the model's prior (estimate/point_fit.h accept_ratio;
  /// docs/correction.md, "Tracking with the robot's model").
  double fit_accept_ratio = estimate::PointFitOptions{}.accept_ratio;
  sim::Material material;  ///< the world's cloth
  /// The cloth of the robot's own simulator (the twin of `rgbd-model`, the simulator planner,
  /// the reference rollout); unset: the world's. A robot that does not know the fabric it
  /// holds models another (`refold eval fabrics`).
  std::optional<sim::Material> robot_material;
  /// The world's simulator options (and the robot's simulator's, where one is used);
  /// `eval correction` takes the bending model its dataset was made with.
  sim::SimOptions sim;
  /// Sets the trigger (controller.threshold) and the optimizers' stop (optimizer.loss_threshold)
  /// to half of it, so that a correction aims well under the trigger and the next check does not
  /// fire again on the same drift. The defaults already keep this ratio (0.003, 0.0015).
  void SetTrigger(double threshold) {
    controller.threshold = threshold;
    optimizer.loss_threshold = threshold / 2;
  }
  /// Where outcomes and predictions are compared with the goal: the trigger's, the
  /// optimizers' and the reported errors' frame (core/metrics.h).
  void SetGoalFrame(GoalFrame frame) {
    controller.goal_frame = frame;
    optimizer.goal_frame = frame;
  }
  GoalFrame goal_frame() const { return controller.goal_frame; }
  /// Throws naming what is wrong: the controller's, optimizer's or scenario's options
  /// (std::invalid_argument), identify_friction, mid_course or oracle without the simulator
  /// planner, the oracle with identify_friction, or a realtime_speedup without realtime
  /// (InputError).
  void Validate() const;
};

/// Runs manipulation `m` from `start` towards `goal`.
correct::FoldResult Fold(const Models& models, const Points& start, const manip::Manipulation& m,
                         const Points& goal, const FoldOptions& options);

/// A goal for `m` from `start`: the manipulation run open loop on the world's simulator
/// (options.material, options.sim) without disturbance, to its settled end.
Points UndisturbedOutcome(const Points& start, const manip::Manipulation& m,
                          const FoldOptions& options);

/// The outcome error (cloth lengths, labels kept) and XY-projection IoU of `outcome` against
/// `goal` in `frame`.
struct OutcomeScore {
  double error = 0, iou = 0;
};
OutcomeScore ScoreOutcome(const Points& outcome, const Points& goal, GoalFrame frame);

/// The settings of a fold, written once for the run logs and the Table IV reports: the
/// pipeline's choices, the controller's, the scenarios' and the material's, the optimizer's
/// shared fields, and each solver's own under "adam", "cem" and "gauss_newton" (their
/// Describe).
nlohmann::json FoldSettings(const FoldOptions& options);

/// The log of one run: its FoldSettings, the scenario, outcome_error and iou in the options'
/// goal frame (and both frames under `world` and `cloth`), the checks, correction times.
nlohmann::json FoldLog(const correct::FoldResult& r, const Points& goal, const FoldOptions& options);

}  // namespace refold::eval
