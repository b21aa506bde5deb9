#include "cli/pipeline.h"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "core/error.h"
#include "correct/calibration.h"
#include "correct/sim_planner.h"

namespace refold::cli {

Pipeline PipelineNamed(const std::string& name) {
  if (name == "best") {
    using correct::BestPipeline;
    return {"rgbd-model", "sim", "adam", BestPipeline::kIdentifyFriction, BestPipeline::kOneStep,
            BestPipeline::kThreshold, "off", 0, -1};
  }
  // the calibration and the trust region: measured in docs/correction.md, "Pipelines"
  if (name == "paper") {
    return {"rgbd", "net", "adam", false, false, 0.003, "sensed-reference", 0.05, -1};
  }
  throw InputError("--pipeline: expected best or paper, got '" + name + "'");
}

bool Given(const CLI::App& cmd, const std::string& name) {
  const CLI::Option* o = cmd.get_option_no_throw(name);
  return o != nullptr && o->count() > 0;
}

void AddPipelineOptions(CLI::App* cmd, PipelineArgs* a, PipelineScope scope) {
  const bool fold = scope == PipelineScope::kFold;
  cmd->add_option("--pipeline", a->pipeline,
                  std::string("best: ") +
                      (fold ? "--estimate rgbd-model --planner sim --identify-friction "
                            : "--planner sim ") +
                      "--one-step --threshold 0.001 | paper: " +
                      (fold ? "--estimate rgbd " : "") +
                      "--planner net --optimizer adam --threshold 0.003" +
                      (fold ? " --calibration sensed-reference --max-total-shift 0.05" : ""))
      ->capture_default_str();
  a->whole_fold = fold;
  Pipeline& c = a->chosen;
  if (fold) {
    cmd->add_option("--estimate", c.estimate,
                    "sim (the simulator's mesh) | rgbd (rendered RGBD -> perception -> VtM + "
                    "refinement) | rgbd-model (rendered RGBD -> perception -> the robot's "
                    "simulator fitted to the points); default: from --pipeline");
  }
  cmd->add_option("--planner", c.planner,
                  "net (the learned predictor) | sim (the robot's simulator, Gauss-Newton on the "
                  "release points); default: from --pipeline");
  cmd->add_option("--optimizer", c.optimizer,
                  "with --planner net: adam | cem; default: adam");
  if (fold) {
    cmd->add_flag("--identify-friction,!--no-identify-friction", c.identify_friction,
                  "with --planner sim: identify the cloth-table friction online; default: from "
                  "--pipeline");
  }
  cmd->add_flag("--one-step,!--no-one-step", c.one_step,
                "with --planner sim: one Gauss-Newton step per correction, checked by one "
                "rollout; default: from --pipeline");
  cmd->add_option("--threshold", c.threshold,
                  "trigger: predicted MSE to the goal, normalized units^2; the correction aims "
                  "under half of it; default: from --pipeline (best 0.001, paper 0.003)");
  if (fold) {
    cmd->add_option("--calibration", c.calibration,
                    "the planner's own error removed from its predictions: off (the paper's "
                    "rule) | start (its error on the plan at frame 0) | reference (at every "
                    "check, its error on the robot's simulated rollout of the plan) | "
                    "sensed-reference (the same with the rollout seen through the sensor and the "
                    "estimator); default: from --pipeline (best off, paper sensed-reference)")
        ->check(CLI::IsMember({"off", "start", "reference", "sensed-reference"}));
    cmd->add_option("--max-total-shift", c.max_total_shift,
                    "trust region of all corrections of a manipulation together: how far each "
                    "hand's release point may move from the initial plan, normalized units (0: "
                    "off); default: from --pipeline (best 0, paper 0.05)");
    cmd->add_option("--min-gain", c.min_gain,
                    "the gate: keep a correction only where the planner predicts it lowers the "
                    "trigger's MSE by at least this fraction, in [0, 1) (one more prediction "
                    "per correction); -1: no gate; default: from --pipeline (-1)")
        ->check(CLI::Range(-1.0, 0.99));
  }
}

void ResolvePipeline(const CLI::App& cmd, PipelineArgs* a) {
  const Pipeline p = PipelineNamed(a->pipeline);
  Pipeline& c = a->chosen;
  if (!Given(cmd, "--estimate")) c.estimate = p.estimate;
  if (!Given(cmd, "--planner")) c.planner = p.planner;
  if (!Given(cmd, "--optimizer")) c.optimizer = p.optimizer;
  const bool sim = c.planner == "sim";
  if (!Given(cmd, "--identify-friction")) c.identify_friction = p.identify_friction && sim;
  if (!Given(cmd, "--one-step")) c.one_step = p.one_step && sim;
  if (!Given(cmd, "--threshold")) c.threshold = p.threshold;
  if (!a->whole_fold) {  // one check has no rollout of the plan and no earlier corrections
    c.calibration = "off";
    c.max_total_shift = 0;
    c.min_gain = -1;
    return;
  }
  if (!Given(cmd, "--calibration")) c.calibration = p.calibration;
  if (!Given(cmd, "--max-total-shift")) c.max_total_shift = p.max_total_shift;
  if (!Given(cmd, "--min-gain")) c.min_gain = p.min_gain;
}

void ApplyPipeline(const Pipeline& p, eval::FoldOptions* o) {
  if (!p.estimate.empty()) o->estimate = eval::ParseEstimateKind(p.estimate);
  o->planner = eval::ParsePlannerKind(p.planner);
  o->optimizer.method = correct::ParseMethod(p.optimizer);
  o->identify_friction = p.identify_friction;
  o->optimizer.gauss_newton.one_step = p.one_step;
  if (!(p.threshold > 0 && std::isfinite(p.threshold))) {
    throw InputError("--threshold must be a finite number > 0");
  }
  o->SetTrigger(p.threshold);
  o->calibration = correct::ParseCalibration(p.calibration);
  o->optimizer.max_total_release_shift = p.max_total_shift;
  if (!(p.min_gain >= -1 && p.min_gain < 1)) {
    throw InputError("--min-gain must be a number in [0, 1), or -1 for no gate");
  }
  o->controller.min_predicted_gain = p.min_gain < 0 ? -1 : p.min_gain;
}

std::string PipelineCommandText(const PipelineArgs& a) {
  const Pipeline p = PipelineNamed(a.pipeline);
  const Pipeline& c = a.chosen;
  const bool sim = c.planner == "sim";
  std::ostringstream s;
  s << std::setprecision(6);
  if (a.pipeline != "best") s << " --pipeline " << a.pipeline;
  if (c.estimate != p.estimate) s << " --estimate " << c.estimate;
  if (c.planner != p.planner) s << " --planner " << c.planner;
  if (c.optimizer != p.optimizer) s << " --optimizer " << c.optimizer;
  if (c.identify_friction != (p.identify_friction && sim)) {
    s << (c.identify_friction ? " --identify-friction" : " --no-identify-friction");
  }
  if (c.one_step != (p.one_step && sim)) s << (c.one_step ? " --one-step" : " --no-one-step");
  if (c.threshold != p.threshold) s << " --threshold " << c.threshold;
  if (a.whole_fold && c.calibration != p.calibration) s << " --calibration " << c.calibration;
  if (a.whole_fold && c.max_total_shift != p.max_total_shift) {
    s << " --max-total-shift " << c.max_total_shift;
  }
  if (a.whole_fold && c.min_gain != p.min_gain) s << " --min-gain " << c.min_gain;
  return s.str();
}

}  // namespace refold::cli
