// `refold demo`: the system on an embedded default. A corner fold of the flat cloth is disturbed
// by the table moving 3 cm along the fold direction (paper §VII-C scenario 3); the shape is
// estimated from rendered RGBD (perception, then the robot's simulator fitted to the points:
// `rgbd-model`); the simulator planner corrects at a trigger of 0.001; the fold runs with and
// without correction, and once more through the paper's pipeline with the compact nets (VtM,
// learned predictor, Adam, trigger 0.003); a small report (Markdown + HTML with the pictures and
// numbers) is written. Uses the committed compact models (models/vtm, models/predictor).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/command.h"
#include "cli/pipeline.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/ply.h"
#include "eval/fold.h"
#include "eval/fold_pictures.h"
#include "nn/threading.h"
#include "render/render.h"

namespace refold::cli {
namespace {
namespace fs = std::filesystem;

std::string Fixed(double x, int p) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(p) << x;
  return s.str();
}

std::string Number(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

// One fold of the demo: its label in the report, its options and what it gave.
struct DemoRun {
  std::string label;
  eval::FoldOptions options;
  correct::FoldResult result;
  nlohmann::json log;
  cv::Scalar color;  ///< its curve in the Fig. 7 plot (the first two runs)
  bool dashed = false;
};

std::string EstimateWords(eval::EstimateKind k) {
  switch (k) {
    case eval::EstimateKind::kRgbd:
      return "rendered RGBD -> GrabCut segmentation -> points -> voxels -> VtM + refinement with "
             "the tracker";
    case eval::EstimateKind::kRgbdModel:
      return "rendered RGBD -> GrabCut segmentation -> points; the robot's simulator replays its "
             "motions and is fitted to the points";
    case eval::EstimateKind::kSim: return "the simulator's mesh";
  }
  return "";
}

std::string PlannerWords(const eval::FoldOptions& o) {
  if (o.planner == eval::PlannerKind::kSim) {
    return "the robot's simulator, friction identified online, one Gauss-Newton step per "
           "correction";
  }
  return "the learned predictor (compact), " + correct::ToString(o.optimizer.method);
}

// One frame for all the outcome panels: centred on the XY box of every shape and wide enough to
// show each whole (a cloth that slid far is framed, not cropped), the same for all, so where
// they lie can be compared.
RenderOptions FrameAll(const std::vector<Points>& shapes) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
  for (const Points& s : shapes) {
    for (Eigen::Index i = 0; i < s.rows(); ++i) {
      const Eigen::Vector2d p(s(i, 0), s(i, 1));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  RenderOptions o;
  o.fixed_centre = true;
  o.centre = (lo + hi) / 2;
  o.extent = std::max(0.40, (hi - lo).maxCoeff() + 0.04);  // meters, 2 cm margin each side
  return o;
}

void AddDemo(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "demo", "Fold under external interference with RGBD estimation, with and without "
              "trajectory correction, and once through the paper's pipeline; writes a report");
  struct Args {
    PipelineArgs pipe;
    std::string models = eval::DefaultModelsDir(), out = "demo";
    std::string manipulation = "1 1 nan nan -1.6 -0.4", scenario = "push";
    bool calibrate = false, reference = false, skip_paper = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--models", a->models, "folder with vtm/ and predictor/")->capture_default_str();
  cmd->add_option("--out", a->out, "report folder")->capture_default_str();
  AddPipelineOptions(cmd, &a->pipe, PipelineScope::kFold);
  cmd->add_option("--manipulation", a->manipulation, "the fold, \"U1 V1 U2 V2 DX DY\"")
      ->capture_default_str();
  cmd->add_option("--scenario", a->scenario, "none | slip | push")->capture_default_str();
  cmd->add_flag("--skip-paper", a->skip_paper,
                "leave out the third fold, through the paper's pipeline; default: off");
  cmd->add_flag("--calibrate", a->calibrate,
                "take the predictor's error on the initial plan as its bias; default: off")
      ->group("Diagnostics and experiments");
  cmd->add_flag("--reference", a->reference,
                "at every check, take the predictor's error on the robot's simulated rollout as "
                "its bias; default: off")
      ->excludes("--calibrate")
      ->group("Diagnostics and experiments");
  cmd->callback([a, cmd]() {
    Stopwatch t0;
    ResolvePipeline(*cmd, &a->pipe);
    eval::FoldOptions o;
    ApplyPipeline(a->pipe.chosen, &o);
    o.scenario = correct::ParseScenario(a->scenario);
    o.calibration = eval::CalibrationFromFlags(a->calibrate, a->reference);
    o.Validate();
    const double threshold = o.controller.threshold;
    const std::string estimate = a->pipe.chosen.estimate;
    const Manipulation m = Manipulation::Parse(a->manipulation);
    std::vector<DemoRun> runs(2);
    runs[0] = {"with correction", o, {}, {}, cv::Scalar(200, 80, 0), false};
    runs[1] = {"without correction", o, {}, {}, cv::Scalar(0, 0, 200), true};
    runs[0].options.controller.correct = true;
    runs[1].options.controller.correct = false;
    if (!a->skip_paper) {
      eval::FoldOptions paper;
      ApplyPipeline(PipelineNamed("paper"), &paper);
      paper.scenario = o.scenario;
      runs.push_back({"paper's pipeline, with correction", paper, {}, {}, {}, false});
    }
    bool need_vtm = false;
    for (const auto& r : runs) need_vtm |= r.options.estimate == eval::EstimateKind::kRgbd;
    EnsureDirectory(a->out);
    nn::ApplyThreadingPolicy();
    eval::Models models = eval::Models::Load(a->models, need_vtm);
    const Points start = FlatCloth();
    // the goal: the same fold, undisturbed, open loop
    Model plain = BuildModel(o.material);
    const Points goal =
        correct::RunFold(plain, start, m, start, {}, o.controller, nullptr, nullptr,
                         nullptr).outcome;
    std::cerr << "demo: goal simulated\n";
    for (auto& r : runs) {
      std::cerr << "demo: folding, " << r.label << "...\n";
      r.result = eval::Fold(models, start, m, goal, r.options);
      r.log = eval::FoldLog(r.result, goal, r.options);
    }
    const fs::path out(a->out);
    WriteGridMeshPly((out / "goal.ply").string(), goal);
    WriteGridMeshPly((out / "outcome_with.ply").string(), runs[0].result.outcome);
    WriteGridMeshPly((out / "outcome_without.ply").string(), runs[1].result.outcome);
    if (runs.size() > 2) WriteGridMeshPly((out / "outcome_paper.ply").string(), runs[2].result.outcome);
    nlohmann::json log = {{"manipulation", m.ToString()},
                          {"with_correction", runs[0].log},
                          {"without_correction", runs[1].log}};
    if (runs.size() > 2) log["paper_pipeline"] = runs[2].log;
    WriteJsonFile((out / "log.json").string(), log);
    // Fig. 7 compares the two runs of one configuration (the paper's row has its own trigger
    // and a scale of its own)
    std::vector<eval::ErrorSeries> series;
    for (size_t k = 0; k < 2; ++k) {
      series.push_back(eval::SeriesOf(runs[k].result, runs[k].label, runs[k].color, runs[k].dashed));
    }
    WritePng((out / "errors.png").string(),
             eval::PlotErrors(series, o.controller.threshold,
                                 "scenario " + a->scenario + ", estimate " + estimate));
    WritePng((out / "filmstrip_with.png").string(),
             eval::Filmstrip(runs[0].result, goal, 5, "with correction"));
    WritePng((out / "filmstrip_without.png").string(),
             eval::Filmstrip(runs[1].result, goal, 5, "without correction"));
    std::vector<Points> shown = {goal};
    for (const auto& r : runs) shown.push_back(r.result.outcome);
    RenderOptions rop = FrameAll(shown);
    rop.title = "goal";
    std::vector<cv::Mat> panels = {RenderMeshPanels(goal, rop)};
    for (const auto& r : runs) {
      rop.title = r.label;
      panels.push_back(RenderMeshPanels(r.result.outcome, rop));
    }
    WritePng((out / "outcomes.png").string(), Tile(panels));
    // per run: corrections, their mean and max time, the mean estimation error at the checks
    struct Stats {
      double tmean = 0, tmax = 0, est = -1;
    };
    std::vector<Stats> stats;
    for (const auto& r : runs) {
      Stats st;
      const auto times = r.result.correction_times();
      for (double t : times) st.tmax = std::max(st.tmax, t), st.tmean += t / times.size();
      double sum = 0;
      int n = 0;
      for (const auto& c : r.result.checks) {
        if (c.estimate_error >= 0) sum += c.estimate_error, ++n;
      }
      if (n > 0) st.est = sum / n;
      stats.push_back(st);
    }
    const double wall =
        t0.Seconds();
    // the numbers, one row per quantity and one column per run, for both reports
    std::vector<std::pair<std::string, std::vector<std::string>>> rows;
    auto row = [&](const std::string& name, auto cell) {
      std::vector<std::string> cells;
      for (size_t k = 0; k < runs.size(); ++k) cells.push_back(cell(k));
      rows.emplace_back(name, cells);
    };
    row("outcome error (cloth lengths)", [&](size_t k) { return Fixed(runs[k].log["outcome_error"], 4); });
    row("IoU with the goal (XY projection)", [&](size_t k) { return Fixed(runs[k].log["iou"], 3); });
    row("corrections", [&](size_t k) { return std::to_string(runs[k].result.corrections()); });
    row("correction time, mean / max (s)", [&](size_t k) {
      return runs[k].result.corrections() ? Fixed(stats[k].tmean, 2) + " / " + Fixed(stats[k].tmax, 2)
                                          : std::string("—");
    });
    row("mean estimation error at the checks (cloth lengths)", [&](size_t k) {
      return stats[k].est >= 0 ? Fixed(stats[k].est, 4) : std::string("n/a");
    });
    const std::string scene =
        "the table moves 3 cm along the fold direction from frame 10 to half the motion";
    const std::string ours = "estimate " + estimate + " (" + EstimateWords(o.estimate) +
                             "); planner: " + PlannerWords(o) + "; trigger MSE > " +
                             Number(threshold);
    const std::string papers =
        runs.size() > 2 ? "estimate rgbd (" + EstimateWords(eval::EstimateKind::kRgbd) +
                              "); planner: " + PlannerWords(runs[2].options) +
                              "; trigger MSE > " + Number(runs[2].options.controller.threshold) +
                              ". The compact nets are far less accurate than the paper's "
                              "(docs/results/README.md)."
                        : std::string();
    const std::string fig7 =
        "Predicted error to the goal at each check, with and without correction (paper Fig. 7)";
    std::ostringstream md;
    md << "# refold demo\n\n"
       << "Manipulation `" << m.ToString() << "` on the flat cloth; scenario **" << a->scenario
       << "**" << (a->scenario == "push" ? " (" + scene + ")" : std::string())
       << ". The goal is the same fold simulated without disturbance; models `" << a->models
       << "`.\n\n- **with / without correction**: " << ours << ".\n";
    if (runs.size() > 2) md << "- **paper's pipeline**: " << papers << "\n";
    md << "\n| |";
    for (const auto& r : runs) md << " " << r.label << " |";
    md << "\n| --- |";
    for (size_t k = 0; k < runs.size(); ++k) md << " --- |";
    for (const auto& [name, cells] : rows) {
      md << "\n| " << name << " |";
      for (const auto& c : cells) md << " " << c << " |";
    }
    md << "\n\nTotal time " << Fixed(wall, 1) << " s.\n\n"
       << "Outcomes (top-down and side views, one frame for all):\n\n![outcomes](outcomes.png)\n\n"
       << fig7 << ":\n\n![errors](errors.png)\n\n"
       << "The fold with correction:\n\n![with](filmstrip_with.png)\n\n"
       << "The fold without correction:\n\n![without](filmstrip_without.png)\n";
    AtomicWriteString((out / "report.md").string(), md.str());
    std::ostringstream html;
    html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>refold demo</title>"
         << "<style>body{font-family:sans-serif;max-width:1300px;margin:1em auto;padding:0 1em}"
         << "img{max-width:100%;height:auto;display:block}table{border-collapse:collapse}"
         << "td,th{border:1px solid #999;padding:4px 8px}td{text-align:right}"
         << "td:first-child{text-align:left}</style></head><body><h1>refold demo</h1>"
         << "<p>Manipulation <code>" << m.ToString() << "</code> on the flat cloth; scenario <b>"
         << a->scenario << "</b>" << (a->scenario == "push" ? " (" + scene + ")" : std::string())
         << ". The goal is the same fold simulated without disturbance.</p><ul>"
         << "<li><b>with / without correction</b>: " << ours << ".</li>";
    if (runs.size() > 2) html << "<li><b>paper's pipeline</b>: " << papers << "</li>";
    html << "</ul><table><tr><th></th>";
    for (const auto& r : runs) html << "<th>" << r.label << "</th>";
    html << "</tr>";
    for (const auto& [name, cells] : rows) {
      html << "<tr><td>" << name << "</td>";
      for (const auto& c : cells) html << "<td>" << c << "</td>";
      html << "</tr>";
    }
    html << "</table><p>Total time " << Fixed(wall, 1) << " s.</p>"
         << "<h2>Outcomes</h2><img src=\"outcomes.png\" alt=\"outcomes\">"
         << "<h2>" << fig7 << "</h2><img src=\"errors.png\" alt=\"errors\">"
         << "<h2>The fold with correction</h2><img src=\"filmstrip_with.png\" alt=\"with\">"
         << "<h2>The fold without correction</h2><img src=\"filmstrip_without.png\" alt=\"without\">"
         << "</body></html>\n";
    AtomicWriteString((out / "report.html").string(), html.str());
    std::cout << "demo: outcome error " << Fixed(runs[0].log["outcome_error"], 4)
              << " with correction, " << Fixed(runs[1].log["outcome_error"], 4) << " without";
    if (runs.size() > 2) {
      std::cout << ", " << Fixed(runs[2].log["outcome_error"], 4) << " by the paper's pipeline";
    }
    std::cout << "; report: " << fs::absolute(out / "report.html").string() << " (and report.md)\n";
  });
}

CommandRegistrar demo_registrar(5, AddDemo);

}  // namespace
}  // namespace refold::cli
