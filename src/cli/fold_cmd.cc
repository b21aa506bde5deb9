// `refold fold`, `refold eval correction` and `refold eval fabrics`: the online
// estimation-prediction-correction cycle on one manipulation, Table IV (paper §VII-F;
// docs/correction.md) and the Fig. 9 protocol (docs/materials.md).

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli/command.h"
#include "cli/pipeline.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/ply.h"
#include "core/stats.h"
#include "eval/correction.h"
#include "eval/fabrics.h"
#include "eval/fold.h"
#include "eval/fold_pictures.h"
#include "nn/threading.h"
#include "render/render.h"

namespace refold::cli {
namespace {
namespace fs = std::filesystem;

struct CommonArgs {
  PipelineArgs pipe;
  std::string scenario = "none", material = "default";
  std::string goal_frame = ToString(correct::ControllerOptions{}.goal_frame);
  std::string models = eval::DefaultModelsDir();
  bool realtime = false, audit = false;
  bool mid_course = false, oracle = false, skip_stalled = false, identify_fabric = false;
  double max_release_shift = correct::OptimizerOptions{}.max_release_shift;
  double cem_sigma_mid = correct::CemOptions{}.sigma_mid;
  double fit_accept_ratio = eval::FoldOptions{}.fit_accept_ratio;
  double realtime_speedup = correct::ControllerOptions{}.realtime_speedup;
  double check_cost = correct::ControllerOptions{}.check_cost_s;
  double correction_cost = correct::ControllerOptions{}.correction_cost_s;
  double time_limit = correct::OptimizerOptions{}.time_limit_s;
  int rollout_threads = correct::GaussNewtonOptions{}.rollout_threads;
  std::optional<int> max_iterations;  ///< the chosen solver's cap; unset: its default
  uint64_t seed = 0;
  correct::ScenarioOptions scenario_options;
};

constexpr const char* kDiagnostics = "Diagnostics and experiments";

// The fold flags of `fold`, `eval correction`, `eval fabrics` and `bench check`, declared
// once, one per statement: a list as long as the flags.
void AddCommon(CLI::App* cmd, CommonArgs* a) {
  AddPipelineOptions(cmd, &a->pipe, PipelineScope::kFold);
  cmd->add_option("--scenario", a->scenario, "none | slip | push (paper §VII-C)")
      ->capture_default_str();
  cmd->add_option("--material", a->material, "default | tshirt | sweater | swimsuit")
      ->capture_default_str();
  cmd->add_option("--models", a->models, "folder with predictor/ and vtm/")->capture_default_str();
  cmd->add_flag("--realtime", a->realtime,
                "the old trajectory runs while a check estimates, predicts and corrects; "
                "default: off (the world waits)");
  cmd->add_option("--check-cost", a->check_cost,
                  "with --realtime: every check keeps the robot busy this long, s, instead of "
                  "its measured time, so the run is the same on any machine (-1: measured)")
      ->capture_default_str();
  cmd->add_option("--correction-cost", a->correction_cost,
                  "with --check-cost: a check that corrects takes this much longer, s")
      ->capture_default_str();
  cmd->add_flag("--identify-fabric", a->identify_fabric,
                "with --planner sim: identify the cloth's fabric online among the material "
                "presets; default: off");
  cmd->add_option("--fit-accept-ratio", a->fit_accept_ratio,
                  "with --estimate rgbd-model: take a fit to the points only when it lowers "
                  "their residual to under this fraction of the model's, in (0, 1]")
      ->capture_default_str();
  cmd->add_option("--goal-frame", a->goal_frame,
                  "where outcome and goal are compared: world | cloth (XY centres together)")
      ->capture_default_str();
  cmd->add_option("--max-release-shift", a->max_release_shift,
                  "trust region of one correction: release-point move, normalized units (0: none)")
      ->capture_default_str();
  cmd->add_option("--max-iterations", a->max_iterations,
                  "cap on one correction's iterations, of the solver in use; default: adam 40 "
                  "steps, cem 6 generations, sim planner 5 Gauss-Newton steps");
  cmd->add_option("--time-limit", a->time_limit, "cap on one correction's wall time, s (0: none)")
      ->capture_default_str();
  cmd->add_option("--rollout-threads", a->rollout_threads,
                  "with --planner sim: threads for one correction's rollouts")
      ->capture_default_str();
  cmd->add_option("--slip-friction", a->scenario_options.slip_friction,
                  "cloth-table friction of the slip scenario")
      ->capture_default_str();
  cmd->add_option("--push-distance", a->scenario_options.push_distance,
                  "table travel of the push scenario, m")
      ->capture_default_str();
  cmd->add_option("--realtime-speedup", a->realtime_speedup,
                  "with --realtime: each check's time counts divided by this")
      ->capture_default_str()
      ->group(kDiagnostics);
  cmd->add_flag("--oracle", a->oracle,
                "with --planner sim: the planner knows the scenario's friction and table motion; "
                "default: off")
      ->excludes("--identify-friction")
      ->group(kDiagnostics);
  cmd->add_flag("--audit", a->audit,
                "after each correction, simulate the rest with the old and the new motions and "
                "log both outcome errors; default: off")
      ->group(kDiagnostics);
  cmd->add_flag("--skip-stalled", a->skip_stalled,
                "with --planner sim: do not repeat a correction that gained under 10 % until the "
                "prediction moves or half its horizon has run; default: off")
      ->group(kDiagnostics);
  cmd->add_flag("--mid-course", a->mid_course,
                "with --planner sim: corrections also move each held hand's path mid-course; "
                "default: off")
      ->group(kDiagnostics);
  cmd->add_option("--cem-sigma-mid", a->cem_sigma_mid,
                  "with --optimizer cem: initial spread of the mid-course offset, normalized "
                  "units (0: release points only)")
      ->capture_default_str()
      ->group(kDiagnostics);
}

// After parsing: the pipeline's choices for what the command line did not give; the oracle
// replaces friction identification unless both are asked for.
void Resolve(const CLI::App& cmd, CommonArgs* a) {
  ResolvePipeline(cmd, &a->pipe);
  if (a->oracle && !Given(cmd, "--identify-friction")) a->pipe.chosen.identify_friction = false;
}

eval::FoldOptions MakeFoldOptions(const CommonArgs& a) {
  eval::FoldOptions o;
  ApplyPipeline(a.pipe.chosen, &o);
  o.scenario = correct::ParseScenario(a.scenario);
  o.material = sim::Material::Named(a.material);
  o.mid_course = a.mid_course;
  o.identify_fabric = a.identify_fabric;
  o.oracle = a.oracle;
  o.controller.realtime = a.realtime;
  o.controller.realtime_speedup = a.realtime_speedup;
  o.controller.check_cost_s = a.check_cost;
  o.controller.correction_cost_s = a.correction_cost;
  o.controller.audit = a.audit;
  o.SetGoalFrame(ParseGoalFrame(a.goal_frame));
  o.optimizer.max_release_shift = a.max_release_shift;
  o.optimizer.cem.sigma_mid = a.cem_sigma_mid;
  o.optimizer.time_limit_s = a.time_limit;
  o.optimizer.gauss_newton.rollout_threads = a.rollout_threads;
  o.optimizer.gauss_newton.skip_stalled = a.skip_stalled;
  if (a.max_iterations) {
    if (o.planner == eval::PlannerKind::kSim) {
      o.optimizer.gauss_newton.max_iterations = *a.max_iterations;
    } else if (o.optimizer.method == correct::Method::kCem) {
      o.optimizer.cem.iterations = *a.max_iterations;
    } else {
      o.optimizer.adam.max_iterations = *a.max_iterations;
    }
  }
  o.rgbd_seed = a.seed;
  o.fit_accept_ratio = a.fit_accept_ratio;
  o.scenario_options = a.scenario_options;
  o.Validate();
  return o;
}

// The options that differ from their defaults, as command-line text, so a report's command
// reproduces it.
std::string NonDefaultOptions(const CommonArgs& a) {
  const CommonArgs d;
  std::ostringstream s;
  s << std::setprecision(6);
  s << PipelineCommandText(a.pipe);
  if (a.material != d.material) s << " --material " << a.material;
  if (a.realtime) s << " --realtime";
  if (a.mid_course) s << " --mid-course";
  if (a.identify_fabric) s << " --identify-fabric";
  if (a.oracle) s << " --oracle";
  if (a.audit) s << " --audit";
  if (a.realtime_speedup != d.realtime_speedup) s << " --realtime-speedup " << a.realtime_speedup;
  if (a.check_cost != d.check_cost) s << " --check-cost " << a.check_cost;
  if (a.correction_cost != d.correction_cost) s << " --correction-cost " << a.correction_cost;
  if (a.goal_frame != d.goal_frame) s << " --goal-frame " << a.goal_frame;
  if (a.time_limit != d.time_limit) s << " --time-limit " << a.time_limit;
  if (a.skip_stalled) s << " --skip-stalled";
  if (a.rollout_threads != d.rollout_threads) s << " --rollout-threads " << a.rollout_threads;
  if (a.max_iterations) s << " --max-iterations " << *a.max_iterations;
  if (a.cem_sigma_mid != d.cem_sigma_mid) s << " --cem-sigma-mid " << a.cem_sigma_mid;
  if (a.fit_accept_ratio != d.fit_accept_ratio) s << " --fit-accept-ratio " << a.fit_accept_ratio;
  if (a.max_release_shift != d.max_release_shift) s << " --max-release-shift " << a.max_release_shift;
  if (a.scenario_options.slip_friction != d.scenario_options.slip_friction) {
    s << " --slip-friction " << a.scenario_options.slip_friction;
  }
  if (a.scenario_options.push_distance != d.scenario_options.push_distance) {
    s << " --push-distance " << a.scenario_options.push_distance;
  }
  return s.str();
}

void AddFold(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "fold", "Fold towards a goal mesh in simulation with online estimation, prediction and "
              "trajectory correction");
  struct Args : CommonArgs {
    std::string goal, manipulation, from, correct = "on", out;
    BendingFlags bending;  // eval correction takes its dataset's
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--goal", a->goal, "goal mesh (32x32 grid PLY, world frame, meters)")->required();
  cmd->add_option("--manipulation", a->manipulation, "initial manipulation \"U1 V1 U2 V2 DX DY\"")
      ->required();
  cmd->add_option("--from", a->from, "start mesh (32x32 grid PLY, world frame, meters); default: "
                  "the flat cloth");
  cmd->add_option("--correct", a->correct, "on | off: the run whose outcome.ply is written "
                  "(the other is logged as its comparison)")->capture_default_str();
  cmd->add_option("--seed", a->seed, "sensor-noise seed of the rgbd paths")->capture_default_str();
  cmd->add_option("--out", a->out, "output folder")->required();
  AddCommon(cmd, a.get());
  AddBendingOptions(cmd, &a->bending);
  cmd->callback([a, cmd]() {
    Resolve(*cmd, a.get());
    // inputs first, models last: bad input fails fast
    if (a->correct != "on" && a->correct != "off") {
      throw InputError("--correct must be on or off, got '" + a->correct + "'");
    }
    eval::FoldOptions o = MakeFoldOptions(*a);
    a->bending.ApplyTo(&o.sim);
    const Points goal = ReadGridMeshPly(a->goal);
    const manip::Manipulation m = manip::Manipulation::Parse(a->manipulation);
    Points start = a->from.empty() ? FlatCloth() : ReadGridMeshPly(a->from);
    CheckGridMesh(start, a->from.empty() ? "flat cloth" : a->from);
    EnsureDirectory(a->out);
    nn::ApplyThreadingPolicy();
    eval::Models models =
        eval::Models::Load(a->models, o.estimate == eval::EstimateKind::kRgbd);
    const bool on = a->correct == "on";
    eval::FoldOptions main = o, other = o;
    main.controller.correct = on;
    other.controller.correct = !on;
    correct::FoldResult r = eval::Fold(models, start, m, goal, main);
    correct::FoldResult cmp = eval::Fold(models, start, m, goal, other);
    WriteGridMeshPly((fs::path(a->out) / "outcome.ply").string(), r.outcome);
    nlohmann::json log = eval::FoldLog(r, goal, main);
    log["pipeline"] = a->pipe.pipeline;
    log["goal"] = a->goal;
    log["manipulation"] = m.ToString();
    nlohmann::json c = eval::FoldLog(cmp, goal, other);
    log["comparison"] = c;
    WriteJsonFile((fs::path(a->out) / "log.json").string(), log);
    const correct::FoldResult& with = on ? r : cmp;
    const correct::FoldResult& without = on ? cmp : r;
    cv::Mat plot = eval::PlotErrors(
        {eval::SeriesOf(with, "with correction", cv::Scalar(200, 80, 0), false),
         eval::SeriesOf(without, "without correction", cv::Scalar(0, 0, 200), true)},
        o.controller.threshold, "scenario " + a->scenario + ", estimate " + a->pipe.chosen.estimate);
    render::WritePng((fs::path(a->out) / "errors.png").string(), plot);
    render::WritePng(
        (fs::path(a->out) / "filmstrip.png").string(),
        eval::Filmstrip(r, goal, 6,
                        std::string("correction ") + a->correct + ": outcome error " +
                            std::to_string(log["outcome_error"].get<double>()) +
                            " cloth lengths, IoU " + std::to_string(log["iou"].get<double>())));
    std::cout << "fold: outcome error " << log["outcome_error"].get<double>() << " (correction "
              << a->correct << ", " << r.corrections() << " corrections), "
              << (on ? "without" : "with") << " correction "
              << c["outcome_error"].get<double>() << "; iou " << log["iou"].get<double>()
              << "; wrote " << a->out << "/{outcome.ply,log.json,errors.png,filmstrip.png}\n";
  });
}

// The perturbation options that differ from their defaults, as command-line text.
std::string PerturbationOptions(const correct::Perturbation& p) {
  const correct::Perturbation d;
  std::ostringstream s;
  s << std::setprecision(6);
  if (p.translation != d.translation) s << " --perturb-translation " << p.translation;
  if (p.rotation_deg != d.rotation_deg) s << " --perturb-rotation " << p.rotation_deg;
  return s.str();
}

// Comma-separated names, in order.
std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string tok; std::getline(ss, tok, ',');) out.push_back(tok);
  return out;
}

// The start perturbation of the experiments' runs (eval correction, eval fabrics).
void AddPerturbationOptions(CLI::App* cmd, uint64_t* seed, correct::Perturbation* p) {
  cmd->add_option("--seed", *seed, "seed of the start perturbations")->capture_default_str();
  cmd->add_option("--perturb-translation", p->translation,
                  "start perturbation: standard deviation of the shift per axis, m")
      ->capture_default_str();
  cmd->add_option("--perturb-rotation", p->rotation_deg,
                  "start perturbation: standard deviation of the turn about z, degrees")
      ->capture_default_str();
}

// --count N, or --sequences A,B,... when chosen
std::string SelectionOptions(int count, const std::vector<int>& sequences) {
  if (sequences.empty()) return " --count " + std::to_string(count);
  std::string out = " --sequences ";
  for (size_t i = 0; i < sequences.size(); ++i) {
    out += (i ? "," : "") + std::to_string(sequences[i]);
  }
  return out;
}

struct EvalCorrectionArgs : CommonArgs {  // the command's flags
  std::string dataset, out, scenarios = "none,slip,push", runs = "both", logs;
  std::vector<int> sequences;
  int count = 50, jobs = 1;
  uint64_t perturb_seed = 1;
  correct::Perturbation perturbation;
};

// The experiment's options the flags ask for.
eval::CorrectionEvalOptions CorrectionEvalOptionsOf(const EvalCorrectionArgs& a) {
  eval::CorrectionEvalOptions o;
  o.logs_dir = a.logs;
  o.fold = MakeFoldOptions(a);
  o.count = a.count;
  o.jobs = a.jobs;
  o.sequences = a.sequences;
  o.seed = a.perturb_seed;
  o.perturbation = a.perturbation;
  if (a.runs == "both") {
    o.runs = {true, true};
  } else if (a.runs == "off" || a.runs == "on") {
    o.runs = {a.runs == "off", a.runs == "on"};
  } else {
    throw InputError("--correct: expected both, off or on, got '" + a.runs + "'");
  }
  o.scenarios.clear();
  for (const std::string& name : SplitNames(a.scenarios)) {
    o.scenarios.push_back(correct::ParseScenario(name));
  }
  o.Validate();
  return o;
}

void RunEvalCorrection(EvalCorrectionArgs& a, const CLI::App& cmd) {
  Resolve(cmd, &a);
  const eval::CorrectionEvalOptions o = CorrectionEvalOptionsOf(a);
  if (!fs::exists(fs::path(a.dataset) / "meta.json")) {
    throw InputError("--dataset " + a.dataset + ": no meta.json (make one with `refold "
                     "generate`)");
  }
  EnsureParentDirectory(a.out);
  if (!a.logs.empty()) EnsureDirectory(a.logs);
  nn::ApplyThreadingPolicy();
  eval::Models models =
      eval::Models::Load(a.models, o.fold.estimate == eval::EstimateKind::kRgbd);
  nlohmann::json r = eval::RunCorrectionEval(models, a.dataset, o);
  std::string command = "refold eval correction --models " + a.models + " --dataset " +
                        a.dataset + " --out " + a.out + SelectionOptions(a.count, a.sequences) +
                        " --scenarios " + a.scenarios + NonDefaultOptions(a) +
                        (a.perturb_seed != 1 ? " --seed " + std::to_string(a.perturb_seed)
                                              : std::string()) +
                        PerturbationOptions(a.perturbation) +
                        (a.runs != "both" ? " --correct " + a.runs : std::string());
  eval::WriteCorrectionReport(r, a.out, command);
  std::cout << "eval correction: wrote " << a.out << ".md and " << a.out << ".json\n";
}

void AddEvalCorrection(CLI::App& app) {
  CLI::App* ev = Group(app, "eval", "Reproduce an experiment of the paper");
  auto* cmd = ev->add_subcommand(
      "correction", "Table IV: outcome error with and without trajectory correction per scenario");
  auto a = std::make_shared<EvalCorrectionArgs>();
  cmd->add_option("--dataset", a->dataset, "dataset directory (its test split)")->required();
  cmd->add_option("--out", a->out, "report path prefix: writes OUT.md and OUT.json")->required();
  auto* count = cmd->add_option("--count", a->count,
                                 "first-in-sequence test manipulations per scenario")
                   ->capture_default_str();
  cmd->add_option("--sequences", a->sequences,
                  "only these test sequences, comma-separated, each with its own start "
                  "perturbation (instead of --count)")
      ->delimiter(',')
      ->excludes(count);
  cmd->add_option("--scenarios", a->scenarios, "comma-separated subset of none,slip,push")
      ->capture_default_str();
  AddPerturbationOptions(cmd, &a->perturb_seed, &a->perturbation);
  cmd->add_option("--correct", a->runs,
                  "which runs: both | off (without correction only) | on (with correction only)")
      ->capture_default_str();
  cmd->add_option("--logs", a->logs,
                  "folder: also write each run's check log to "
                  "LOGS/<scenario>-<sequence>-<with|without>.json; default: none");
  cmd->add_option("--jobs", a->jobs,
                  "runs at once, one thread each (the report does not depend on it; its "
                  "timings do, where the threads share cores)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  AddCommon(cmd, a.get());
  cmd->callback([a, cmd]() { RunEvalCorrection(*a, *cmd); });
}

// ---------------------------------------------------------------- refold eval fabrics

void AddEvalFabrics(CLI::App& app) {
  CLI::App* ev = Group(app, "eval", "Reproduce an experiment of the paper");
  auto* cmd = ev->add_subcommand(
      "fabrics", "Fig. 9 protocol: goals folded on one fabric, attempted on every fabric with "
                 "and without correction, scored by IoU");
  struct Args : CommonArgs {
    std::string out, fabrics = "default,tshirt,sweater,swimsuit", goal_fabric = "default";
    bool robot_knows_fabric = false;
    int jobs = 1;
    uint64_t perturb_seed = 1;
    correct::Perturbation perturbation;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--out", a->out, "report path prefix: writes OUT.md, OUT.json and OUT.png")
      ->required();
  cmd->add_option("--fabrics", a->fabrics, "comma-separated fabrics the goals are attempted on")
      ->capture_default_str();
  cmd->add_option("--goal-fabric", a->goal_fabric, "the fabric the goals are folded on")
      ->capture_default_str();
  cmd->add_flag("--robot-knows-fabric", a->robot_knows_fabric,
                "the robot's simulator models the world's fabric; default: the goal fabric's");
  AddPerturbationOptions(cmd, &a->perturb_seed, &a->perturbation);
  cmd->add_option("--jobs", a->jobs, "runs at once, one thread each (the report does not depend "
                                     "on it)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  AddCommon(cmd, a.get());
  cmd->callback([a, cmd]() {
    Resolve(*cmd, a.get());
    if (Given(*cmd, "--material")) {
      throw InputError("eval fabrics: the fabrics are --fabrics and --goal-fabric, not --material");
    }
    eval::FabricsEvalOptions o;
    o.fold = MakeFoldOptions(*a);
    o.fabrics = SplitNames(a->fabrics);
    o.goal_fabric = a->goal_fabric;
    o.robot_knows_fabric = a->robot_knows_fabric;
    o.perturbation = a->perturbation;
    o.seed = a->perturb_seed;
    o.jobs = a->jobs;
    o.Validate();
    EnsureParentDirectory(a->out);
    nn::ApplyThreadingPolicy();
    eval::Models models =
        eval::Models::Load(a->models, o.fold.estimate == eval::EstimateKind::kRgbd);
    const eval::FabricsResult r = eval::RunFabricsEval(models, o);
    const Args d;
    std::string command = "refold eval fabrics --models " + a->models + " --out " + a->out +
                          NonDefaultOptions(*a) + PerturbationOptions(a->perturbation);
    if (a->fabrics != d.fabrics) command += " --fabrics " + a->fabrics;
    if (a->goal_fabric != d.goal_fabric) command += " --goal-fabric " + a->goal_fabric;
    if (a->robot_knows_fabric) command += " --robot-knows-fabric";
    if (a->perturb_seed != 1) command += " --seed " + std::to_string(a->perturb_seed);
    eval::WriteFabricsReport(r, a->out, command);
    std::cout << "eval fabrics: mean IoU " << r.report["iou_mean"]["with_correction"].get<double>()
              << " with correction, " << r.report["iou_mean"]["without_correction"].get<double>()
              << " without (paper 0.904); wrote " << a->out << ".{md,json,png}\n";
  });
}

// ---------------------------------------------------------------- refold bench check

double MedianOf(const std::vector<double>& v) { return Summarize(v).median; }

// What a robot's computer spends on one check of the online cycle:
// the estimate from the camera frame and the prediction of the rest of the manipulation, over
// every check of a few folds through the chosen pipeline, with correction off so that every
// check is the same work. The simulated camera's rendering is timed apart: a real camera
// renders nothing.
void AddBenchCheck(CLI::App& app) {
  CLI::App* bench = Group(app, "bench", "Measure speed on this machine");
  auto* cmd = bench->add_subcommand(
      "check", "Median time of one check of the online cycle (the estimate from the camera "
               "frame, the prediction of the rest) through the chosen pipeline");
  struct Args : CommonArgs {
    std::string manipulation = "-1 -1 -1 1 1.4 0";
    int runs = 3;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  a->scenario = "push";
  cmd->add_option("--manipulation", a->manipulation, "the fold \"U1 V1 U2 V2 DX DY\"")
      ->capture_default_str();
  cmd->add_option("--runs", a->runs, "folds, each with its own sensor-noise seed")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "print JSON");
  AddCommon(cmd, a.get());
  cmd->callback([a, cmd]() {
    Resolve(*cmd, a.get());
    eval::FoldOptions o = MakeFoldOptions(*a);
    o.controller.correct = false;
    const manip::Manipulation m = manip::Manipulation::Parse(a->manipulation);
    auto plan = nn::ApplyThreadingPolicy();
    eval::Models models = eval::Models::Load(a->models, o.estimate == eval::EstimateKind::kRgbd);
    const Points start = FlatCloth();
    const Points goal = eval::UndisturbedOutcome(start, m, o);
    std::vector<double> estimate, predict, check, sensor;
    for (int k = 0; k < a->runs; ++k) {
      o.rgbd_seed = static_cast<uint64_t>(k);
      const correct::FoldResult r = eval::Fold(models, start, m, goal, o);
      for (const auto& c : r.checks) {
        estimate.push_back(1e3 * c.estimate_s);
        predict.push_back(1e3 * c.predict_s);
        check.push_back(1e3 * (c.estimate_s + c.predict_s));
        sensor.push_back(1e3 * c.sensor_s);
      }
    }
    nlohmann::json j = {{"benchmark", "check"},
                        {"pipeline", a->pipe.pipeline},
                        {"estimate", a->pipe.chosen.estimate},
                        {"planner", a->pipe.chosen.planner},
                        {"manipulation", m.ToString()},
                        {"scenario", a->scenario},
                        {"checks", check.size()},
                        {"estimate_ms_median", MedianOf(estimate)},
                        {"prediction_ms_median", MedianOf(predict)},
                        {"check_ms_median", MedianOf(check)},
                        {"sensor_ms_median", MedianOf(sensor)},
                        {"threads", plan.ToString()}};
    if (a->json) {
      std::cout << j.dump(1) << "\n";
      return;
    }
    std::printf("check (%s: estimate %s, planner %s), %zu checks of %d folds: estimate %.1f ms, "
                "prediction %.1f ms, check %.1f ms (medians, wall); the simulated camera's "
                "render %.1f ms apart\n",
                a->pipe.pipeline.c_str(), a->pipe.chosen.estimate.c_str(),
                a->pipe.chosen.planner.c_str(), check.size(), a->runs, MedianOf(estimate),
                MedianOf(predict), MedianOf(check), MedianOf(sensor));
  });
}

CommandRegistrar fold_registrar(60, AddFold);
CommandRegistrar bench_check_registrar(91, AddBenchCheck);
CommandRegistrar eval_registrar(61, AddEvalCorrection);
CommandRegistrar eval_fabrics_registrar(61, AddEvalFabrics);

}  // namespace
}  // namespace refold::cli
