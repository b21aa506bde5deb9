#include "eval/fold.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "core/enum_names.h"
#include "core/error.h"
#include "core/metrics.h"
#include "correct/sim_planner.h"

namespace refold::eval {

using correct::CalibratedPlanner;
using correct::Calibration;
using correct::Disturbance;
using correct::Estimator;
using correct::FoldResult;
using correct::ModelTrackingEstimator;
using correct::NetPlanner;
using correct::Planner;
using correct::RgbdEstimator;
using correct::Scenario;
using correct::SimEstimator;
using correct::SimPlanner;

Models Models::Load(const std::string& dir, bool need_vtm) {
  namespace fs = std::filesystem;
  Models m;
  const std::string p = (fs::path(dir) / "predictor").string();
  if (!fs::exists(fs::path(p) / "model.json")) {
    throw InputError("models: " + p + "/model.json is missing; train the predictor with "
                     "`refold train predictor --dataset DATA --out " + p + "`");
  }
  m.predictor = std::make_unique<predict::Predictor>(predict::Predictor::Load(p));
  if (need_vtm) {
    const std::string v = (fs::path(dir) / "vtm").string();
    if (!fs::exists(fs::path(v) / "model.json")) {
      throw InputError("models: " + v + "/model.json is missing; train the VtM net with "
                       "`refold train vtm --dataset DATA --out " + v + "`");
    }
    m.vtm = std::make_unique<estimate::VtmModel>(estimate::VtmModel::Load(v));
  }
  return m;
}

namespace {
constexpr EnumNames<EstimateKind, 3> kEstimateNames = {{{EstimateKind::kSim, "sim"},
                                                        {EstimateKind::kRgbd, "rgbd"},
                                                        {EstimateKind::kRgbdModel, "rgbd-model"}}};
constexpr EnumNames<PlannerKind, 2> kPlannerNames = {
    {{PlannerKind::kNet, "net"}, {PlannerKind::kSim, "sim"}}};
}  // namespace

EstimateKind ParseEstimateKind(const std::string& name) {
  return ParseEnum(kEstimateNames, name, "estimate path");
}

std::string ToString(EstimateKind k) { return EnumName(kEstimateNames, k); }

PlannerKind ParsePlannerKind(const std::string& name) {
  return ParseEnum(kPlannerNames, name, "planner");
}

std::string ToString(PlannerKind k) { return EnumName(kPlannerNames, k); }

Calibration CalibrationFromFlags(bool calibrate, bool reference) {
  return reference ? Calibration::kReference : calibrate ? Calibration::kStart : Calibration::kOff;
}

void FoldOptions::Validate() const {
  if (controller.goal_frame != optimizer.goal_frame) {
    throw std::logic_error("FoldOptions: the controller and the optimizer compare with the goal "
                           "in different frames (use SetGoalFrame)");
  }
  controller.Validate();
  optimizer.Validate();
  scenario_options.Validate();
  if (controller.realtime_speedup != 1.0 && !controller.realtime) {
    throw InputError("--realtime-speedup needs --realtime");
  }
  if (identify_friction && planner != PlannerKind::kSim) {
    throw InputError("friction identification (--identify-friction) needs the simulator planner "
                     "(--planner sim)");
  }
  if (mid_course && planner != PlannerKind::kSim) {
    throw InputError("mid-course shaping (--mid-course) needs the simulator planner "
                     "(--planner sim)");
  }
  if (oracle && planner != PlannerKind::kSim) {
    throw InputError("the oracle (--oracle) needs the simulator planner (--planner sim)");
  }
  if (!(fit_accept_ratio > 0 && fit_accept_ratio <= 1)) {
    throw InputError("--fit-accept-ratio must be in (0, 1], got " + std::to_string(fit_accept_ratio));
  }
  if (oracle && identify_friction) {
    throw InputError("--oracle and --identify-friction exclude each other: the oracle knows the "
                     "friction");
  }
}

FoldResult Fold(const Models& models, const Points& start, const Manipulation& m,
                const Points& goal, const FoldOptions& o) {
  o.Validate();
  Model model = ScenarioModel(o.scenario, o.material, o.scenario_options);
  Disturbance d = DisturbanceFor(o.scenario, m, start, o.controller.arc, o.scenario_options);
  // the robot's own simulator: nominal friction, no disturbance (built only when used)
  std::optional<Model> nominal;
  if (o.planner == PlannerKind::kSim || o.calibration == Calibration::kReference ||
      o.estimate == EstimateKind::kRgbdModel) {
    nominal = ScenarioModel(Scenario::kNone, o.material, o.scenario_options);
  }
  std::unique_ptr<Planner> raw;
  if (o.planner == PlannerKind::kSim) {
    auto sim = std::make_unique<SimPlanner>(
        o.oracle ? model : *nominal, o.optimizer, o.controller.arc.settle_frames,
        o.identify_friction ? SimPlanner::DefaultFrictionCandidates() : std::vector<double>{});
    if (o.oracle) sim->SetTableMotion([d](int f) { return d.TableMotion(f); });
    sim->ShapeMidCourse(o.mid_course);
    raw = std::move(sim);
  } else {
    raw = std::make_unique<NetPlanner>(models.predictor.get(), o.optimizer);
  }
  CalibratedPlanner planner(raw.get(), o.calibration);
  if (o.calibration == Calibration::kReference) {
    // its rollout of the plan, before the robot starts
    planner.SetReference(SimulateReference(*nominal, start, m, o.controller));
  }
  SimEstimator sim;
  std::unique_ptr<Estimator> rgbd;
  Estimator* est = &sim;
  if (o.estimate == EstimateKind::kRgbd) {
    if (!models.vtm) throw InputError("models: the rgbd estimate path needs MODELS_DIR/vtm");
    rgbd = std::make_unique<RgbdEstimator>(models.vtm.get(), o.rgbd_seed);
    est = rgbd.get();
  } else if (o.estimate == EstimateKind::kRgbdModel) {
    estimate::PointFitOptions fit;
    fit.accept_ratio = o.fit_accept_ratio;
    rgbd = std::make_unique<ModelTrackingEstimator>(*nominal, o.rgbd_seed, fit);
    est = rgbd.get();
  }
  return RunFold(model, start, m, goal, d, o.controller, est, &planner);
}

OutcomeScore ScoreOutcome(const Points& outcome, const Points& goal, GoalFrame frame) {
  const Points framed = InGoalFrame(outcome, goal, frame);
  return {MeanVertexError(framed, goal), XyIou(framed, goal)};
}

nlohmann::json FoldLog(const FoldResult& r, const Points& goal, const FoldOptions& o) {
  nlohmann::json j;
  j["scenario"] = ToString(o.scenario);
  j["estimate"] = ToString(o.estimate);
  j["correct"] = o.controller.correct;
  j["realtime"] = o.controller.realtime;
  j["realtime_delay"] = "estimate + prediction + correction";
  j["realtime_speedup"] = o.controller.realtime_speedup;
  j["optimizer"] = ToString(o.optimizer.method);
  j["calibration"] = ToString(o.calibration);
  j["planner"] = ToString(o.planner);
  j["identify_friction"] = o.identify_friction;
  j["mid_course"] = o.mid_course;
  j["oracle"] = o.oracle;
  j["skip_stalled"] = o.optimizer.skip_stalled;
  j["rollout_threads"] = o.optimizer.rollout_threads;
  j["one_step"] = o.optimizer.one_step;
  j["fit_accept_ratio"] = o.fit_accept_ratio;
  j["max_iterations"] = o.optimizer.max_iterations;
  j["material"] = o.material.name;
  j["threshold"] = o.controller.threshold;
  j["motion_frames"] = r.motion_frames;
  j["total_frames"] = r.total_frames;
  j["goal_frame"] = ToString(o.goal_frame());
  for (GoalFrame f : {GoalFrame::kWorld, GoalFrame::kCloth}) {
    const OutcomeScore s = ScoreOutcome(r.outcome, goal, f);
    j[ToString(f)] = {{"outcome_error", s.error}, {"iou", s.iou}};
    if (f == o.goal_frame()) {
      j["outcome_error"] = s.error;
      j["iou"] = s.iou;
    }
  }
  j["corrections"] = r.corrections();
  j["corrections_skipped"] = r.skipped();
  j["wall_s"] = r.wall_s;
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : r.checks) {
    checks.push_back({{"frame", c.frame},
                      {"predicted_error", c.predicted_mse},
                      {"triggered", c.triggered},
                      {"corrected", c.corrected},
                      {"correction_skipped", c.skipped},
                      {"predicted_error_after", c.predicted_mse_after},
                      {"correction_s", c.correction_s},
                      {"correction_cpu_s", c.correction_cpu_s},
                      {"correction_iterations", c.correction_iterations},
                      {"correction_rollouts", c.correction_rollouts},
                      {"late_frames", c.late_frames},
                      {"busy_frames", c.busy_frames},
                      {"prepare_s", c.prepare_s},
                      {"estimate_s", c.estimate_s},
                      {"sensor_s", c.sensor_s},
                      {"estimate_error", c.estimate_error},
                      {"predict_s", c.predict_s}});
    if (c.audit_error_old >= 0) {
      checks.back()["audit_error_old"] = c.audit_error_old;
      checks.back()["audit_error_new"] = c.audit_error_new;
    }
  }
  j["checks"] = checks;
  return j;
}

}  // namespace refold::eval
