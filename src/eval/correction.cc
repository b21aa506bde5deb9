#include "eval/correction.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/parallel.h"
#include "data/store.h"
#include "eval/report_text.h"

namespace refold::eval {
namespace {

double Mean(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The q-quantile (0 <= q <= 1) by linear interpolation between order statistics.
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double at = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(at);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (at - lo) * (v[hi] - v[lo]);
}

double Max(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
}

nlohmann::json Num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

// The report's words for the settings' calibration.
std::string CalibrationNote(const nlohmann::json& settings) {
  const std::string c = settings["calibration"].get<std::string>();
  if (c == "start") return "; **calibrated goal** (the predictor's error on the initial plan is removed)";
  if (c == "reference") {
    return "; **reference calibration** (at each check, the predictor's error on the robot's "
           "own rollout of the plan is removed)";
  }
  if (c == "sensed-reference") {
    return "; **sensed reference calibration** (at each check, the estimator's and the "
           "predictor's error on the robot's own rollout of the plan, as its camera sees it, "
           "is removed)";
  }
  return "";
}

// Simulator settings of the dataset, so the undisturbed scenario matches its physics.
void ApplyDatasetSettings(const nlohmann::json& meta, FoldOptions* fold) {
  if (meta.contains("material") && meta["material"].is_string()) {
    fold->material = sim::Material::Named(meta["material"].get<std::string>());
  }
  if (meta.contains("friction") && meta["friction"].is_number()) {
    fold->material.table_friction = meta["friction"].get<double>();
  }
  if (meta.contains("generator") && meta["generator"].is_object()) {
    const auto& g = meta["generator"];
    if (g.contains("speed") && g["speed"].is_number()) {
      fold->controller.arc.speed = g["speed"].get<double>();
    }
    // a dataset without arc_height was made on the paper's circle
    fold->controller.arc.height_scale =
        g.contains("arc_height") && g["arc_height"].is_number() ? g["arc_height"].get<double>()
                                                                : 1.0;
    // a dataset without sim.bending was made with the springs
    const bool has_bending = g.contains("sim") && g["sim"].is_object() &&
                             g["sim"].contains("bending") && g["sim"]["bending"].is_string();
    fold->sim.bending = has_bending ? sim::ParseBendingModel(g["sim"]["bending"].get<std::string>())
                                    : sim::BendingModel::kSprings;
    if (has_bending && g["sim"].contains("bend_iterations") &&
        g["sim"]["bend_iterations"].is_number_integer()) {
      fold->sim.bend_iterations = g["sim"]["bend_iterations"].get<int>();
    }
    if (has_bending && g["sim"].contains("strain_limit") && g["sim"]["strain_limit"].is_number()) {
      fold->sim.strain_limit = g["sim"]["strain_limit"].get<double>();
    }
  }
}

}  // namespace

void CorrectionEvalOptions::Validate() const {
  if (count < 1) throw std::invalid_argument("CorrectionEvalOptions.count must be >= 1");
  if (jobs < 1 || jobs > 256) {
    throw std::invalid_argument("CorrectionEvalOptions.jobs must be in [1, 256]");
  }
  for (size_t i = 0; i < sequences.size(); ++i) {
    if (std::count(sequences.begin(), sequences.end(), sequences[i]) > 1) {
      throw std::invalid_argument("CorrectionEvalOptions.sequences: " +
                                  std::to_string(sequences[i]) + " is listed twice");
    }
  }
  if (scenarios.empty()) throw std::invalid_argument("CorrectionEvalOptions.scenarios is empty");
  if (!runs[0] && !runs[1]) throw std::invalid_argument("CorrectionEvalOptions.runs: none chosen");
  perturbation.Validate();
  fold.Validate();
}

namespace {

// One manipulation of the test set: its plan, perturbed start and recorded outcome (the goal).
struct TestManipulation {
  int id = 0;
  manip::Manipulation m;
  Points start, goal;
};

// One fold and its scores in both goal frames (indexed by GoalFrame).
struct RunOutcome {
  correct::FoldResult result;
  double error[2] = {0, 0}, iou[2] = {0, 0};
  nlohmann::json by_frame;
};

RunOutcome RunOne(const Models& models, const TestManipulation& t,
                  const FoldOptions& fo) {
  RunOutcome o;
  o.result = Fold(models, t.start, t.m, t.goal, fo);
  for (GoalFrame f : {GoalFrame::kWorld, GoalFrame::kCloth}) {
    const OutcomeScore s = ScoreOutcome(o.result.outcome, t.goal, f);
    o.error[static_cast<int>(f)] = s.error;
    o.iou[static_cast<int>(f)] = s.iou;
    o.by_frame[ToString(f)] = {{"outcome_error", s.error}, {"iou", s.iou}};
  }
  return o;
}

// The test manipulations of `ids`, read on one thread (the runs may then run in parallel).
std::vector<TestManipulation> LoadTests(const data::Dataset& ds, const std::vector<int>& ids,
                                        const CorrectionEvalOptions& options) {
  std::vector<TestManipulation> tests;
  for (int id : ids) {
    auto header = ds.Header(id);
    if (header->spans.empty()) continue;
    const int first = header->spans[0][0], last = header->spans[0][1];
    const auto& row = header->manipulations[0];
    TestManipulation t;
    t.id = id;
    t.m = manip::Manipulation::FromArray({row[0], row[1], row[2], row[3], row[4], row[5]});
    t.start = correct::PerturbStart(ds.Frame(id, first), options.perturbation, options.seed,
                                    static_cast<uint64_t>(id));
    t.goal = ds.Frame(id, last);
    tests.push_back(std::move(t));
  }
  return tests;
}

// One run of a scenario: a test manipulation, with or without correction.
struct Run {
  int test = 0;  ///< index in the tests
  int with = 0;  ///< 1: with correction
};

// Every run of scenario `sc` on options.jobs threads (writing each run's log and a progress line
// as it ends), returned in order, so that the tally is the same for any number of jobs.
std::vector<RunOutcome> RunScenario(const Models& models,
                                    const std::vector<TestManipulation>& tests,
                                    const std::vector<Run>& todo, const FoldOptions& base,
                                    correct::Scenario sc, const CorrectionEvalOptions& options) {
  const std::string name = correct::ToString(sc);
  const int chosen = static_cast<int>(base.goal_frame());
  std::vector<RunOutcome> outcomes(todo.size());
  std::mutex log_mu;
  ParallelFor(static_cast<int>(todo.size()), options.jobs, [&](int k) {
    const auto [i, with] = todo[k];
    FoldOptions fo = base;
    fo.scenario = sc;
    fo.controller.correct = with == 1;
    outcomes[k] = RunOne(models, tests[i], fo);
    const correct::FoldResult& r = outcomes[k].result;
    if (!options.logs_dir.empty()) {
      AtomicWriteString(options.logs_dir + "/" + name + "-" + std::to_string(tests[i].id) + "-" +
                            (with ? "with" : "without") + ".json",
                        FoldLog(r, tests[i].goal, fo).dump(1) + "\n");
    }
    if (options.progress) {
      std::lock_guard<std::mutex> lock(log_mu);
      std::cerr << "eval correction: " << name << " seq " << tests[i].id
                << (with ? " with" : " without") << " correction: error "
                << outcomes[k].error[chosen] << ", iou " << outcomes[k].iou[chosen] << ", "
                << r.corrections() << " corrections (" << r.skipped() << " skipped, "
                << r.gated() << " gated), "
                << r.wall_s << " s\n";
    }
  });
  return outcomes;
}

// The timings of every run of the report.
struct Timings {
  std::vector<double> correction_s, correction_cpu_s;
  std::vector<double> check_s;  ///< estimate + prediction of every check with correction on
  /// each check's prediction time over the frames it predicted, of every run: how fast this
  /// machine is, which realtime results depend on
  std::vector<double> prediction_s_per_frame;
};

// One scenario's numbers, tallied run by run in order.
struct ScenarioTally {
  // the errors and IoUs in both goal frames, for the report's comparison: [frame][with]
  std::vector<double> err[2][2], iou[2][2];
  // the errors of the manipulations whose run with correction corrected at least once
  // (with, without) and of the rest (never over the trigger: with = without)
  std::vector<double> corrected_err[2], uncorrected_err;
  std::vector<double> times;  ///< correction wall times
  /// every check's estimate error against the world's mesh (runs with correction), and how many
  /// of those estimates were the estimator's model alone (its fit refused, nothing in view)
  std::vector<double> estimate_err;
  int estimate_model_only = 0;
  int corrections = 0, audited = 0, helped = 0;
  double audit_gain = 0;  ///< sum over audited corrections of (old - new) true error

  // Adds one run (`chosen`: the goal frame of table4) and returns its entry of the report's
  // "runs".
  nlohmann::json Add(const RunOutcome& o, const std::string& name, int id, int with, int chosen,
                     bool have_without, Timings* t) {
    const correct::FoldResult& r = o.result;
    for (int f = 0; f < 2; ++f) {
      err[f][with].push_back(o.error[f]);
      iou[f][with].push_back(o.iou[f]);
    }
    const double e = err[chosen][with].back(), u = iou[chosen][with].back();
    const auto ct = r.correction_times();
    const auto cc = r.correction_cpu_times();
    std::vector<int> rollouts, frames;  // of each correction, as ct and cc
    for (const auto& c : r.checks) {
      if (c.corrected) rollouts.push_back(c.correction_rollouts), frames.push_back(c.frame);
      if (with == 1) t->check_s.push_back(c.estimate_s + c.predict_s);
      const int predicted = r.total_frames - c.frame;
      if (c.predict_s > 0 && predicted > 0) {
        t->prediction_s_per_frame.push_back(c.predict_s / predicted);
      }
    }
    if (with == 1) {
      for (const auto& c : r.checks) {
        estimate_err.push_back(c.estimate_error);
        estimate_model_only += c.estimate_model_only;
      }
      times.insert(times.end(), ct.begin(), ct.end());
      t->correction_cpu_s.insert(t->correction_cpu_s.end(), cc.begin(), cc.end());
      corrections += r.corrections();
      if (r.corrections() > 0) {
        if (have_without) {  // the split needs the run without correction
          corrected_err[0].push_back(err[chosen][0].back());
          corrected_err[1].push_back(e);
        }
      } else {
        uncorrected_err.push_back(e);
      }
      for (const auto& c : r.checks) {
        if (c.audit_error_old < 0) continue;
        ++audited;
        helped += c.audit_error_new < c.audit_error_old;
        audit_gain += c.audit_error_old - c.audit_error_new;
      }
    }
    return {{"scenario", name},
            {"sequence", id},
            {"correct", with == 1},
            {"outcome_error", e},
            {"iou", u},
            {"world", o.by_frame["world"]},
            {"cloth", o.by_frame["cloth"]},
            {"corrections", r.corrections()},
            {"corrections_skipped", r.skipped()},
            {"corrections_gated", r.gated()},
            {"correction_s", ct},
            {"correction_cpu_s", cc},
            {"correction_rollouts", rollouts},
            {"correction_frames", frames},
            {"motion_frames", r.motion_frames},
            {"wall_s", r.wall_s}};
  }

  // The scenario's entries of table4, iou, by_goal_frame, details, triggered and audit.
  void Write(const std::string& name, int chosen, nlohmann::json* report) const {
    nlohmann::json& rep = *report;
    const auto& e = err[chosen];
    const auto& u = iou[chosen];
    rep["table4"][name] = {{"with_correction", Num(Mean(e[1]))},
                           {"without_correction", Num(Mean(e[0]))}};
    rep["iou"][name] = {{"with_correction", Num(Mean(u[1]))},
                        {"without_correction", Num(Mean(u[0]))}};
    for (GoalFrame f : {GoalFrame::kWorld, GoalFrame::kCloth}) {
      const int k = static_cast<int>(f);
      rep["by_goal_frame"][ToString(f)][name] = {
          {"outcome_error", {{"with_correction", Num(Mean(err[k][1]))},
                             {"without_correction", Num(Mean(err[k][0]))}}},
          {"iou", {{"with_correction", Num(Mean(iou[k][1]))},
                   {"without_correction", Num(Mean(iou[k][0]))}}}};
    }
    rep["details"][name] = {{"median_error_with", Num(Median(e[1]))},
                            {"median_error_without", Num(Median(e[0]))},
                            {"corrections", corrections},
                            {"correction_time_median_s", Num(Median(times))},
                            {"correction_time_max_s", Num(Max(times))}};
    rep["triggered"][name] = {{"count", corrected_err[1].size()},
                              {"with_correction", Num(Mean(corrected_err[1]))},
                              {"without_correction", Num(Mean(corrected_err[0]))},
                              {"untriggered_count", uncorrected_err.size()},
                              {"untriggered_error", Num(Mean(uncorrected_err))}};
    rep["estimate"][name] = {{"checks", estimate_err.size()},
                             {"error_mean", Num(Mean(estimate_err))},
                             {"error_p90", Num(Quantile(estimate_err, 0.9))},
                             {"error_max", Num(Max(estimate_err))},
                             {"model_only", estimate_model_only}};
    if (audited > 0) {
      rep["audit"][name] = {{"corrections", audited},
                            {"helped", helped},
                            {"mean_error_change", -audit_gain / audited}};
    }
  }
};

}  // namespace

nlohmann::json RunCorrectionEval(const Models& models, const std::string& dataset_dir,
                                 const CorrectionEvalOptions& options) {
  options.Validate();
  data::Dataset ds(dataset_dir);
  std::vector<int> ids = ds.Split("test");
  if (ids.empty()) throw InputError(dataset_dir + ": the test split is empty");
  if (!options.sequences.empty()) {
    for (int id : options.sequences) {
      if (std::find(ids.begin(), ids.end(), id) == ids.end()) {
        throw InputError(dataset_dir + ": sequence " + std::to_string(id) +
                         " is not in the test split");
      }
    }
    ids = options.sequences;
  } else if (static_cast<int>(ids.size()) > options.count) {
    ids.resize(options.count);
  }
  FoldOptions base = options.fold;
  ApplyDatasetSettings(ds.meta(), &base);
  const std::vector<TestManipulation> tests = LoadTests(ds, ids, options);

  nlohmann::json report;
  report["dataset"] = dataset_dir;
  report["manipulations"] = ids.size();
  report["settings"] = FoldSettings(base);
  report["settings"]["perturbation"] = {{"translation_m", options.perturbation.translation},
                                        {"rotation_deg", options.perturbation.rotation_deg},
                                        {"seed", options.seed}};
  report["settings"]["runs"] = {{"without_correction", options.runs[0]},
                                {"with_correction", options.runs[1]}};
  report["settings"]["predictor"] = models.predictor->config().preset;
  Timings timings;
  nlohmann::json runs = nlohmann::json::array();
  Stopwatch t0;
  const int chosen = static_cast<int>(base.goal_frame());  // the frame of table4 and iou
  std::vector<Run> todo;
  for (int i = 0; i < static_cast<int>(tests.size()); ++i) {
    for (int with = 0; with < 2; ++with) {
      if (options.runs[with]) todo.push_back({i, with});
    }
  }
  for (correct::Scenario sc : options.scenarios) {
    const std::string name = correct::ToString(sc);
    const std::vector<RunOutcome> outcomes = RunScenario(models, tests, todo, base, sc, options);
    ScenarioTally tally;
    for (size_t k = 0; k < todo.size(); ++k) {
      runs.push_back(tally.Add(outcomes[k], name, tests[todo[k].test].id, todo[k].with, chosen,
                               options.runs[0], &timings));
    }
    timings.correction_s.insert(timings.correction_s.end(), tally.times.begin(),
                                tally.times.end());
    tally.Write(name, chosen, &report);
  }
  const Timings& t = timings;
  report["correction_time_s"] = {{"median", Num(Median(t.correction_s))},
                                 {"max", Num(Max(t.correction_s))},
                                 {"count", t.correction_s.size()}};
  report["correction_cpu_s"] = {{"median", Num(Median(t.correction_cpu_s))},
                                {"max", Num(Max(t.correction_cpu_s))}};
  // what every check costs before any correction: the robot waits for it too, or (realtime)
  // acts on a state that old
  report["check_time_s"] = {{"median", Num(Median(t.check_s))},
                            {"max", Num(Max(t.check_s))},
                            {"count", t.check_s.size()}};
  report["prediction_s_per_frame"] = {{"median", Num(Median(t.prediction_s_per_frame))},
                                      {"count", t.prediction_s_per_frame.size()}};
  report["wall_s"] = t0.Seconds();
  report["runs"] = runs;
  return report;
}

namespace {
// How a report says which estimate path its checks used.
std::string EstimateText(const std::string& kind) {
  if (kind == "rgbd") return "rendered RGBD through perception, VtM and the tracker (the paper's)";
  if (kind == "rgbd-model") {
    return "**rendered RGBD through perception, fitted by the robot's simulator** (rgbd-model)";
  }
  return "the simulator's mesh";
}
}  // namespace

namespace {

std::string Cell(const nlohmann::json& x, int places = 4) {
  return x.is_number() ? Fixed(x.get<double>(), places) : std::string("n/a");
}

const std::map<std::string, std::string>& ScenarioTitles() {
  static const std::map<std::string, std::string> titles = {
      {"none", "1. Undisturbed"}, {"slip", "2. Cloth slipping"}, {"push", "3. External disruption"}};
  return titles;
}

// The planner part of the report's first sentence.
std::string PlannerText(const nlohmann::json& st) {
  if (st["planner"].get<std::string>() != "sim") return "optimizer " + st["optimizer"].get<std::string>();
  const auto& gn = st["gauss_newton"];
  return std::string("**planner: the robot's own simulator** (Gauss-Newton on the release points") +
         (st.value("mid_course", false) ? " and mid-course" : "") +
         (st.value("identify_friction", false) ? ", friction identified online" : "") +
         (gn["skip_stalled"].get<bool>() ? ", stalled searches not repeated" : "") +
         (gn["one_step"].get<bool>() ? ", **one step per correction**" : "") +
         (st.value("oracle", false) ? "; **oracle**: it knows the scenario's friction and table motion)"
                                    : ")");
}

// How the world's time runs while a check works.
std::string TimingText(const nlohmann::json& st) {
  if (!st["realtime"].get<bool>()) return "; the world waits while correcting";
  std::string text =
      "; **realtime** (the old trajectory runs while the check estimates, predicts and corrects)";
  if (st.value("realtime_speedup", 1.0) != 1.0) {
    text += " with each check's time divided by " + Plain(st["realtime_speedup"].get<double>()) +
            " (**diagnostic**: a computer that much faster)";
  }
  if (st.value("check_cost_s", -1.0) >= 0) {
    text += " on a **cost model**: a check takes " + Plain(st["check_cost_s"].get<double>()) +
            " s and a correction " + Plain(st.value("correction_cost_s", 0.0)) +
            " s more, whatever this machine measured";
  }
  return text;
}

// The title, the command, what was run and Table IV itself.
void WriteTable4(const nlohmann::json& r, const std::string& command, std::ostream& md) {
  const auto& st = r["settings"];
  const bool cloth_frame = st.value("goal_frame", "world") == "cloth";
  md << "# Table IV: error between outcome shape and goal shape\n\n"
     << "Command: `" << command << "`\n\n"
     << r["manipulations"].get<int>() << " first-in-sequence test manipulations of `"
     << r["dataset"].get<std::string>() << "` per scenario; estimate = "
     << EstimateText(st.value("estimate", std::string("sim"))) << "; " << PlannerText(st)
     << TimingText(st) << CalibrationNote(st) << "; goal frame **"
     << st.value("goal_frame", "world") << "** ("
     << (cloth_frame ? "outcome and goal compared with their XY centres together, as the paper's "
                       "normalized format centres every shape"
                     : "outcome and goal compared where they lie on the table")
     << ", docs/conventions.md). Unit: length of the side of the cloth.\n\n"
     << "| Scenario | With correction | No correction | paper (with / without) | IoU with | IoU without |\n"
     << "| --- | --- | --- | --- | --- | --- |\n";
  const std::map<std::string, std::string> paper = {
      {"none", "0.022 / 0.026"}, {"slip", "0.048 / 0.059"}, {"push", "0.031 / n/a"}};
  for (const std::string name : {"none", "slip", "push"}) {
    if (!r["table4"].contains(name)) continue;
    const auto& row = r["table4"][name];
    md << "| " << ScenarioTitles().at(name) << " | " << Cell(row["with_correction"]) << " | "
       << Cell(row["without_correction"]) << " | " << paper.at(name) << " | "
       << Cell(r["iou"][name]["with_correction"], 3) << " | "
       << Cell(r["iou"][name]["without_correction"], 3) << " |\n";
  }
}

// What the corrections, checks and predictions cost on this machine.
void WriteTimes(const nlohmann::json& r, std::ostream& md) {
  md << "\nCorrection time on this CPU (" << r["correction_time_s"]["count"].get<int>()
     << " corrections): median " << Cell(r["correction_time_s"]["median"], 3) << " s, max "
     << Cell(r["correction_time_s"]["max"], 3) << " s wall (paper: 1-20 s); CPU time of its threads median "
     << Cell(r["correction_cpu_s"]["median"], 3) << " s, max " << Cell(r["correction_cpu_s"]["max"], 3)
     << " s (wall time includes waiting for a core on a shared machine).";
  if (r.contains("check_time_s") && r["check_time_s"]["count"].get<int>() > 0) {
    md << " Every check's estimate and prediction, before any correction ("
       << r["check_time_s"]["count"].get<int>() << " checks): median "
       << Cell(r["check_time_s"]["median"], 3) << " s, max " << Cell(r["check_time_s"]["max"], 3)
       << " s wall.";
  }
  if (r.contains("prediction_s_per_frame") && r["prediction_s_per_frame"]["count"].get<int>() > 0) {
    md << " A prediction took a median "
       << Cell(Num(1e3 * r["prediction_s_per_frame"]["median"].get<double>()), 3)
       << " ms per frame it predicted: the speed of this machine, on which realtime results "
          "depend (the same runs on a machine twice as fast are half as late).";
  }
  md << "\n\n";
}

// One optional per-scenario table: `intro` (ending in the header rows), then a row per
// scenario present in r[key], its cells made by `cells`.
void WriteScenarioTable(
    const nlohmann::json& r, const std::string& key, const std::string& intro,
    const std::function<std::string(const std::string&, const nlohmann::json&)>& cells,
    std::ostream& md) {
  if (!r.contains(key)) return;
  md << intro;
  for (const std::string name : {"none", "slip", "push"}) {
    if (!r[key].contains(name)) continue;
    md << "| " << ScenarioTitles().at(name) << " | " << cells(name, r[key][name]) << " |\n";
  }
  md << "\n";
}

// The breakdowns: goal frames, triggered or not, the estimates, the audit.
void WriteBreakdowns(const nlohmann::json& r, std::ostream& md) {
  if (r.contains("by_goal_frame")) {
    const auto& c = r["by_goal_frame"]["cloth"];
    WriteScenarioTable(
        r["by_goal_frame"], "world",
        "The same runs scored in both goal frames (the trigger and the corrector used the one "
        "above):\n\n| Scenario | world: with | world: without | cloth: with | cloth: "
        "without | cloth IoU with | cloth IoU without |\n| --- | --- | --- | --- | --- | --- "
        "| --- |\n",
        [&](const std::string& name, const nlohmann::json& w) {
          return Cell(w["outcome_error"]["with_correction"]) + " | " +
                 Cell(w["outcome_error"]["without_correction"]) + " | " +
                 Cell(c[name]["outcome_error"]["with_correction"]) + " | " +
                 Cell(c[name]["outcome_error"]["without_correction"]) + " | " +
                 Cell(c[name]["iou"]["with_correction"], 3) + " | " +
                 Cell(c[name]["iou"]["without_correction"], 3);
        },
        md);
  }
  WriteScenarioTable(
      r, "triggered",
      "Where the error is: the manipulations that corrected at least once, and the rest, "
      "whose predicted error never crossed the trigger (their runs with and without "
      "correction are the same):\n\n| Scenario | corrected: count | with | without | never "
      "triggered: count | error |\n| --- | --- | --- | --- | --- | --- |\n",
      [](const std::string&, const nlohmann::json& t) {
        return std::to_string(t["count"].get<int>()) + " | " + Cell(t["with_correction"]) +
               " | " + Cell(t["without_correction"]) + " | " +
               std::to_string(t["untriggered_count"].get<int>()) + " | " +
               Cell(t["untriggered_error"]);
      },
      md);
  WriteScenarioTable(
      r, "estimate",
      "The estimate at every check of the runs with correction, against the world's mesh "
      "(mean vertex distance); \"model only\": checks whose estimate was the estimator's "
      "model alone, its fit to the points refused or nothing in view:\n\n| Scenario | "
      "checks | mean | 90th percentile | worst | model only |\n| --- | --- | --- | --- | --- "
      "| --- |\n",
      [](const std::string&, const nlohmann::json& e) {
        return std::to_string(e["checks"].get<int>()) + " | " + Cell(e["error_mean"]) + " | " +
               Cell(e["error_p90"]) + " | " + Cell(e["error_max"]) + " | " +
               std::to_string(e["model_only"].get<int>());
      },
      md);
  WriteScenarioTable(
      r, "audit",
      "Audit (each correction's rest of the manipulation simulated open loop with the old "
      "and the new motions):\n\n| Scenario | corrections | lowered the true error | mean "
      "change of the true error |\n| --- | --- | --- | --- |\n",
      [](const std::string&, const nlohmann::json& a) {
        return std::to_string(a["corrections"].get<int>()) + " | " +
               std::to_string(a["helped"].get<int>()) + " | " + Cell(a["mean_error_change"]);
      },
      md);
}

// The report's words for the gate (ControllerOptions::min_predicted_gain; < 0: none).
std::string GateWords(double min_gain) {
  if (min_gain < 0) return "";
  return "; a correction kept only where the predictor expects it to lower that MSE by at least " +
         Cell(100 * min_gain, 0) + " %";
}

// The scenarios' and trigger's settings, and where the runs are.
void WriteSettings(const nlohmann::json& r, const std::string& prefix, std::ostream& md) {
  const auto& st = r["settings"];
  md << "Settings: start perturbation N(0, " << st["perturbation"]["translation_m"].get<double>()
     << " m) per axis and N(0, " << st["perturbation"]["rotation_deg"].get<double>()
     << " deg) about z (seed " << st["perturbation"]["seed"].get<uint64_t>()
     << "); slip table friction " << st["slip_friction"].get<double>() << "; push "
     << st["push_distance_m"].get<double>() << " m along d from frame "
     << st["push_from"].get<int>() << " to half the motion frames; trigger MSE > "
     << st["threshold"].get<double>() << " every " << st["check_interval"].get<int>()
     << " frames" << GateWords(st.value("min_predicted_gain", -1.0))
     << "; trust region per correction " << st["max_release_shift"].get<double>()
     << ", per manipulation " << st["max_total_release_shift"].get<double>()
     << " (normalized units, 0 = none); predictor preset " << st["predictor"].get<std::string>()
     << (st.value("estimate", std::string("sim")) == "rgbd-model"
             ? "; a fit to the points taken when its residual is under " +
                   Cell(st.value("fit_accept_ratio", 1.0), 2) + " of the model's"
             : std::string())
     << ".\n\n"
     << "Total wall time " << Cell(r["wall_s"], 1) << " s. Every run is in " << prefix
     << ".json.\n";
}

}  // namespace

void WriteCorrectionReport(const nlohmann::json& r, const std::string& prefix,
                           const std::string& command) {
  AtomicWriteString(prefix + ".json", r.dump(2) + "\n");
  std::ostringstream md;
  WriteTable4(r, command, md);
  WriteTimes(r, md);
  WriteBreakdowns(r, md);
  WriteSettings(r, prefix, md);
  AtomicWriteString(prefix + ".md", md.str());
}

}  // namespace refold::eval
