// `refold correct`: one check of the online cycle (paper §III-A, Fig. 1 (b)-(d)) on a shape the
// caller estimated, for a robot that runs its own loop: predict the outcome of the remaining
// motions, compare it with the goal and, when the trigger fires, write the corrected motions.
// It is the check `refold fold` makes every 10 frames (correct/controller.h PredictCheck,
// CorrectCheck), without the simulated world (docs/correction.md, "One check on a robot").

#include <filesystem>
#include <iostream>

#include "cli/command.h"
#include "cli/pipeline.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/grid.h"
#include "core/metrics.h"
#include "core/ply.h"
#include "correct/controller.h"
#include "correct/scenario.h"
#include "correct/sim_planner.h"
#include "eval/fold.h"
#include "nn/threading.h"
#include "predict/motions_json.h"
#include "render/render.h"

namespace refold::cli {
namespace {
namespace fs = std::filesystem;

// The zero rows at the end of `m` (the settle frames, when the file does not say).
int TrailingZeroRows(const predict::HandMotions& m) {
  int n = 0;
  for (auto f = m.rbegin(); f != m.rend() && (*f)[0].isZero() && (*f)[1].isZero(); ++f) ++n;
  return n;
}

// Per hand, how far the corrected motions move the release point (world, m).
nlohmann::json ReleaseShift(const predict::HandMotions& before, const predict::HandMotions& after) {
  nlohmann::json j = nlohmann::json::array();
  for (int h = 0; h < 2; ++h) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < before.size(); ++k) d += after[k][h] - before[k][h];
    j.push_back({d.x(), d.y(), d.z()});
  }
  return j;
}

struct Args {  // the command's flags
  std::string mesh, start, grasp, motions, goal, out, models = eval::DefaultModelsDir();
  PipelineArgs pipe;
  std::string material = "default";
  std::string goal_frame = ToString(correct::ControllerOptions{}.goal_frame);
  int settle = 0;
  bool force = false, json = false;
};

// The check's inputs, read and validated: the shape now, the start and goal, the remaining
// motions with their settle frames.
struct CheckInputs {
  correct::ShapeEstimate now;
  Points start, goal;
  predict::HandMotions remaining;
  int free_frames = 0, settle = 0;
};

CheckInputs ReadCheckInputs(const Args& a) {
  CheckInputs in;
  in.now.mesh = ReadGridMeshPly(a.mesh);  // rejects what is not a finite 32x32 grid
  in.start = a.start.empty() ? in.now.mesh : ReadGridMeshPly(a.start);
  in.goal = ReadGridMeshPly(a.goal);
  in.now.grasped = ParseGrasp(a.grasp, "--grasp");
  predict::MotionsFile file = predict::ReadMotionsJson(a.motions);
  in.remaining = std::move(file.motions);
  const int file_settle =
      file.settle_frames >= 0 ? file.settle_frames : TrailingZeroRows(in.remaining);
  in.free_frames = static_cast<int>(in.remaining.size()) - file_settle;
  if (in.free_frames < 1) {
    throw InputError(a.motions + ": no motion frames left (every row is a settle frame), "
                     "nothing to correct");
  }
  correct::CheckIdleHandsStill(in.remaining, in.now.grasped, a.motions, "--grasp");
  in.remaining.resize(in.remaining.size() + a.settle,
                      {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  in.settle = file_settle + a.settle;
  return in;
}

// The fold options the flags ask for; refuses flags that do not fit the chosen planner.
eval::FoldOptions CheckOptions(Args& a, const CLI::App& cmd) {
  ResolvePipeline(cmd, &a.pipe);
  eval::FoldOptions o;
  ApplyPipeline(a.pipe.chosen, &o);
  o.material = sim::Material::Named(a.material);
  o.SetGoalFrame(ParseGoalFrame(a.goal_frame));
  o.Validate();
  const bool sim = o.planner == eval::PlannerKind::kSim;
  if (a.pipe.chosen.one_step && !sim) throw InputError("--one-step needs --planner sim");
  if (cmd.count("--material") > 0 && !sim) throw InputError("--material needs --planner sim");
  if (cmd.count("--optimizer") > 0 && sim) {
    throw InputError("--optimizer is the learned predictor's (--planner net); the simulator "
                     "planner uses Gauss-Newton");
  }
  return o;
}

// decision.png: the goal, the predicted outcome, the corrected one.
void WriteDecisionPicture(const std::string& path, const Points& goal, const Points& predicted,
                          double mse, const Points& corrected_outcome, bool corrected,
                          double mse_after) {
  render::RenderOptions ro;
  ro.title = "goal";
  const cv::Mat g = render::RenderMeshPanels(goal, ro);
  ro.title = "predicted, MSE " + std::to_string(mse);
  const cv::Mat before = render::RenderMeshPanels(predicted, ro);
  ro.title = corrected ? "corrected, MSE " + std::to_string(mse_after) : std::string("not corrected");
  const cv::Mat after = render::RenderMeshPanels(corrected_outcome, ro);
  render::WritePng(path, render::Tile({g, before, after}, true));
}

void Run(Args& args, const CLI::App& cmd) {
  // inputs first, models last: bad input fails fast
  const eval::FoldOptions o = CheckOptions(args, cmd);
  const Args& a = args;
  const CheckInputs in = ReadCheckInputs(a);
  EnsureDirectory(a.out);
  nn::ApplyThreadingPolicy();

  eval::Models models;
  std::unique_ptr<correct::Planner> planner;
  if (o.planner == eval::PlannerKind::kSim) {
    planner = std::make_unique<correct::SimPlanner>(
        correct::ScenarioModel(correct::Scenario::kNone, o.material, {}, o.sim), o.optimizer,
        in.settle);
  } else {
    models = eval::Models::Load(a.models, false);
    planner = std::make_unique<correct::NetPlanner>(models.predictor.get(), o.optimizer);
  }
  planner->Begin(in.start, in.goal);
  const correct::CheckResult r =
      correct::RunCheck(*planner, in.now, in.remaining, in.free_frames, in.goal,
                        o.controller.threshold, o.goal_frame(), a.force);
  const correct::CheckPrediction& p = r.prediction;
  nlohmann::json d;
  d["pipeline"] = a.pipe.pipeline;
  d["planner"] = a.pipe.chosen.planner;
  if (o.planner == eval::PlannerKind::kNet) d["optimizer"] = a.pipe.chosen.optimizer;
  d["one_step"] = o.optimizer.gauss_newton.one_step;
  d["goal_frame"] = a.goal_frame;
  d["threshold"] = o.controller.threshold;
  d["free_frames"] = in.free_frames;
  d["settle_frames"] = in.settle;
  d["predicted_mse"] = p.mse;
  d["predicted_error"] = MeanVertexError(InGoalFrame(p.outcome, in.goal, o.goal_frame()), in.goal);
  d["triggered"] = p.triggered;
  d["predict_s"] = r.predict_s;
  Points corrected_outcome = p.outcome;
  if (r.correction_ran) {
    const correct::CorrectionSummary& s = r.correction;
    d["correction"] = {{"method", s.method},     {"iterations", s.iterations},
                       {"rollouts", s.rollouts}, {"initial_mse", s.initial_mse},
                       {"final_mse", s.final_mse}, {"time_s", s.time_s},
                       {"cpu_s", s.cpu_s},       {"converged", s.converged},
                       {"message", s.message}};
    if (r.corrected) {
      corrected_outcome = planner->PredictOutcome(in.now, r.motions);
      d["release_shift_m"] = ReleaseShift(in.remaining, r.motions);
    }
  }
  d["corrected"] = r.corrected;
  const double mse_after =
      NormalizedMse(InGoalFrame(corrected_outcome, in.goal, o.goal_frame()), in.goal);
  d["predicted_mse_after"] = mse_after;
  const fs::path out(a.out);
  WriteJsonFile((out / "motions.json").string(), predict::MotionsJson(r.motions, in.settle));
  WriteGridMeshPly((out / "predicted.ply").string(), p.outcome);
  WriteGridMeshPly((out / "corrected.ply").string(), corrected_outcome);
  WriteJsonFile((out / "decision.json").string(), d);
  WriteDecisionPicture((out / "decision.png").string(), in.goal, p.outcome, p.mse,
                       corrected_outcome, r.corrected, mse_after);
  if (a.json) {
    std::cout << d.dump(2) << "\n";
  } else {
    std::cout << "correct: predicted MSE " << p.mse << " (trigger " << o.controller.threshold
              << "), " << (r.corrected ? "corrected to " : "not corrected: ") << mse_after
              << "; wrote " << a.out
              << "/{motions.json,decision.json,predicted.ply,corrected.ply,decision.png}\n";
  }
}

void AddCorrect(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "correct",
      "One check of the online cycle on an estimated shape (for a robot's own loop): predict the "
      "outcome of the remaining motions, compare it with the goal, write corrected motions when "
      "the trigger fires");
  auto a = std::make_shared<Args>();
  cmd->add_option("--mesh", a->mesh,
                  "the cloth now (PLY, 32x32 grid, world frame, meters; e.g. `refold estimate`'s "
                  "output)")
      ->required();
  cmd->add_option("--grasp", a->grasp,
                  "\"U1 V1 U2 V2\": the geodesic points hand 0 and hand 1 hold (nan nan: none)")
      ->required();
  cmd->add_option("--motions", a->motions,
                  "JSON of the remaining per-frame hand motions from now on, meters (the rest of "
                  "`refold manip --json`'s rows; its settle_frames are kept)")
      ->required();
  cmd->add_option("--goal", a->goal, "goal mesh (32x32 grid PLY, world frame, meters)")->required();
  cmd->add_option("--out", a->out,
                  "output folder: motions.json, decision.json, predicted.ply, corrected.ply, "
                  "decision.png")
      ->required();
  cmd->add_option("--start", a->start,
                  "the cloth at the manipulation's first frame (PLY); default: --mesh");
  cmd->add_option("--settle", a->settle,
                  "zero-motion frames to append after the file's settle frames, in [0, 1000]")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--models", a->models, "folder with predictor/")->capture_default_str();
  AddPipelineOptions(cmd, &a->pipe, PipelineScope::kCheck);
  cmd->add_option("--material", a->material,
                  "with --planner sim: default | tshirt | sweater | swimsuit")
      ->capture_default_str();
  cmd->add_option("--goal-frame", a->goal_frame,
                  "where prediction and goal are compared: world | cloth (XY centres together)")
      ->capture_default_str();
  cmd->add_flag("--force", a->force, "correct even when the trigger does not fire; default: off");
  cmd->add_flag("--json", a->json, "print decision.json on stdout; default: off");
  cmd->callback([a, cmd] { Run(*a, *cmd); });
}

CommandRegistrar reg(62, AddCorrect);

}  // namespace
}  // namespace refold::cli
