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
using correct::MeshSensor;
using correct::ModelTrackingEstimator;
using correct::NetPlanner;
using correct::Planner;
using correct::RgbdEstimator;
using correct::RgbdSensor;
using correct::Scenario;
using correct::Sensor;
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

void FoldOptions::Validate() const {
  if (controller.goal_frame != optimizer.goal_frame) {
    throw std::logic_error("FoldOptions: the controller and the optimizer compare with the goal "
                           "in different frames (use SetGoalFrame)");
  }
  // the flags' own words first; the structs' checks name their fields
  if (controller.check_cost_s >= 0 && !controller.realtime) {
    throw InputError("--check-cost needs --realtime");
  }
  if (controller.check_cost_s >= 0 && controller.realtime_speedup != 1.0) {
    throw InputError("--check-cost and --realtime-speedup: give one (a cost model replaces the "
                     "measured times that the speed-up divides)");
  }
  if (controller.correction_cost_s > 0 && controller.check_cost_s < 0) {
    throw InputError("--correction-cost needs --check-cost");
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
  if (identify_fabric && planner != PlannerKind::kSim) {
    throw InputError("fabric identification (--identify-fabric) needs the simulator planner "
                     "(--planner sim)");
  }
  if (calibration == Calibration::kSensedReference && controller.realtime) {
    throw InputError("--calibration sensed-reference sees the plan at every check interval, "
                     "which a realtime run (--realtime) does not keep: give another "
                     "--calibration");
  }
  if (oracle && identify_friction) {
    throw InputError("--oracle and --identify-friction exclude each other: the oracle knows the "
                     "friction");
  }
}

Points UndisturbedOutcome(const Points& start, const manip::Manipulation& m,
                          const FoldOptions& options) {
  return correct::RunFold(sim::BuildModel(options.material, options.sim), start, m, start, {},
                          options.controller, nullptr, nullptr, nullptr)
      .outcome;
}

namespace {

// The sensor and the estimator of `o.estimate`: the simulator's mesh, or the camera (noise
// seeded by `seed`) and an estimate from it; `nominal` is the robot's simulator (rgbd-model).
struct Sensing {
  std::unique_ptr<Sensor> sensor;
  std::unique_ptr<Estimator> estimator;
};
Sensing MakeSensing(const Models& models, const FoldOptions& o,
                    const std::optional<sim::Model>& nominal, uint64_t seed) {
  Sensing s;
  if (o.estimate == EstimateKind::kSim) {
    s.sensor = std::make_unique<MeshSensor>();
    s.estimator = std::make_unique<SimEstimator>();
    return s;
  }
  s.sensor = std::make_unique<RgbdSensor>(seed);
  if (o.estimate == EstimateKind::kRgbd) {
    if (!models.vtm) throw InputError("models: the rgbd estimate path needs MODELS_DIR/vtm");
    s.estimator = std::make_unique<RgbdEstimator>(models.vtm.get());
  } else {
    estimate::PointFitOptions fit;
    fit.accept_ratio = o.fit_accept_ratio;
    s.estimator = std::make_unique<ModelTrackingEstimator>(*nominal, fit);
  }
  return s;
}

// The sensed reference's camera noise: a seed of its own (the robot cannot know the noise of the
// frames it will take).
constexpr uint64_t kReferenceSeedOffset = 0x9e3779b97f4a7c15ULL;

}  // namespace

FoldResult Fold(const Models& models, const Points& start, const manip::Manipulation& m,
                const Points& goal, const FoldOptions& o) {
  o.Validate();
  sim::Model model = ScenarioModel(o.scenario, o.material, o.scenario_options, o.sim);
  Disturbance d = DisturbanceFor(o.scenario, m, start, o.controller.arc, o.scenario_options);
  // the robot's own simulator: nominal friction, no disturbance (built only when used)
  std::optional<sim::Model> nominal;
  if (o.planner == PlannerKind::kSim || correct::UsesReference(o.calibration) ||
      o.estimate == EstimateKind::kRgbdModel) {
    nominal = ScenarioModel(Scenario::kNone, o.robot_material.value_or(o.material),
                            o.scenario_options, o.sim);
  }
  std::unique_ptr<Planner> raw;
  if (o.planner == PlannerKind::kSim) {
    auto sim = std::make_unique<SimPlanner>(
        o.oracle ? model : *nominal, o.optimizer, o.controller.arc.settle_frames,
        o.identify_friction ? SimPlanner::DefaultFrictionCandidates() : std::vector<double>{},
        o.identify_fabric ? SimPlanner::FabricCandidates(nominal->material)
                          : std::vector<sim::Material>{});
    if (o.oracle) sim->SetTableMotion([d](int f) { return d.TableMotion(f); });
    sim->ShapeMidCourse(o.mid_course);
    raw = std::move(sim);
  } else {
    raw = std::make_unique<NetPlanner>(models.predictor.get(), o.optimizer);
  }
  CalibratedPlanner planner(raw.get(), o.calibration);
  // its rollout of the plan, before the robot starts
  if (o.calibration == Calibration::kReference) {
    planner.SetReference(SimulateReference(*nominal, start, m, o.controller));
  } else if (o.calibration == Calibration::kSensedReference) {
    Sensing seen = MakeSensing(models, o, nominal, o.rgbd_seed ^ kReferenceSeedOffset);
    planner.SetReference(SenseReference(*nominal, start, m, o.controller, seen.sensor.get(),
                                        seen.estimator.get()));
  }
  Sensing seen = MakeSensing(models, o, nominal, o.rgbd_seed);
  return RunFold(model, start, m, goal, d, o.controller, seen.sensor.get(), seen.estimator.get(),
                 &planner);
}

OutcomeScore ScoreOutcome(const Points& outcome, const Points& goal, GoalFrame frame) {
  const Points framed = InGoalFrame(outcome, goal, frame);
  return {MeanVertexError(framed, goal), XyIou(framed, goal)};
}

namespace {

// Writes each described field of an options struct as a JSON member.
struct JsonFields {
  nlohmann::json* j;
  template <class T>
  void operator()(const char* name, const T& value, const char* /*doc*/) const {
    (*j)[name] = value;
  }
};

// The described fields of `options` (its Describe), as one JSON object.
template <class Options>
nlohmann::json Described(Options options) {
  nlohmann::json j = nlohmann::json::object();
  options.Describe(JsonFields{&j});
  return j;
}

}  // namespace

nlohmann::json FoldSettings(const FoldOptions& o) {
  nlohmann::json j = {
      {"estimate", ToString(o.estimate)},
      {"planner", ToString(o.planner)},
      {"optimizer", correct::ToString(o.optimizer.method)},
      {"calibration", correct::ToString(o.calibration)},
      {"identify_friction", o.identify_friction},
      {"identify_fabric", o.identify_fabric},
      {"mid_course", o.mid_course},
      {"oracle", o.oracle},
      {"fit_accept_ratio", o.fit_accept_ratio},
      {"threshold", o.controller.threshold},
      {"min_predicted_gain", o.controller.min_predicted_gain},
      {"check_interval", o.controller.check_interval},
      {"goal_frame", ToString(o.goal_frame())},
      {"realtime", o.controller.realtime},
      // what delays a realtime correction
      {"realtime_delay", o.controller.check_cost_s >= 0 ? "the cost model: check_cost_s, + "
                                                          "correction_cost_s when it corrects"
                                                        : "estimate + prediction + correction"},
      {"realtime_speedup", o.controller.realtime_speedup},
      {"check_cost_s", o.controller.check_cost_s},
      {"correction_cost_s", o.controller.correction_cost_s},
      {"slip_friction", o.scenario_options.slip_friction},
      {"push_distance_m", o.scenario_options.push_distance},
      {"push_from", o.scenario_options.push_from},
      {"material", o.material.name},
      {"robot_material", o.robot_material.value_or(o.material).name},
      {"table_friction", o.material.table_friction},
      {"bending", sim::BendingModelName(o.sim.bending)},
      {"speed", o.controller.arc.speed},
      {"arc_height", o.controller.arc.height_scale}};
  j.update(Described(o.optimizer));
  j["adam"] = Described(o.optimizer.adam);
  j["cem"] = Described(o.optimizer.cem);
  j["gauss_newton"] = Described(o.optimizer.gauss_newton);
  return j;
}

nlohmann::json FoldLog(const FoldResult& r, const Points& goal, const FoldOptions& o) {
  nlohmann::json j = FoldSettings(o);
  j["scenario"] = ToString(o.scenario);
  j["correct"] = o.controller.correct;
  j["motion_frames"] = r.motion_frames;
  j["total_frames"] = r.total_frames;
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
  j["corrections_gated"] = r.gated();
  j["wall_s"] = r.wall_s;
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& c : r.checks) {
    checks.push_back({{"frame", c.frame},
                      {"predicted_error", c.predicted_mse},
                      {"triggered", c.triggered},
                      {"corrected", c.corrected},
                      {"correction_skipped", c.skipped},
                      {"correction_gated", c.gated},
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
                      {"estimate_model_only", c.estimate_model_only},
                      {"belief", c.belief},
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
