#include "eval/demo.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/grid.h"
#include "core/ply.h"
#include "eval/fold_pictures.h"
#include "eval/report_text.h"
#include "render/render.h"
#include "sim/model.h"

namespace refold::eval {
namespace {
namespace fs = std::filesystem;

// One fold of the demo: its label in the report, its options and what it gave.
struct DemoRun {
  std::string label;
  FoldOptions options;
  correct::FoldResult result;
  nlohmann::json log;
  cv::Scalar color;  ///< its curve in the Fig. 7 plot (the first two runs)
  bool dashed = false;
};

std::string EstimateWords(EstimateKind k) {
  switch (k) {
    case EstimateKind::kRgbd:
      return "rendered RGBD -> GrabCut segmentation -> points -> voxels -> VtM + refinement with "
             "the tracker";
    case EstimateKind::kRgbdModel:
      return "rendered RGBD -> GrabCut segmentation -> points; the robot's simulator replays its "
             "motions and is fitted to the points";
    case EstimateKind::kSim: return "the simulator's mesh";
  }
  return "";
}

std::string PlannerWords(const FoldOptions& o) {
  if (o.planner == PlannerKind::kSim) {
    return "the robot's simulator, friction identified online, one Gauss-Newton step per "
           "correction";
  }
  return "the learned predictor, " + correct::ToString(o.optimizer.method);
}

// One frame for all the outcome panels: centred on the XY box of every shape and wide enough to
// show each whole (a cloth that slid far is framed, not cropped), the same for all, so where
// they lie can be compared.
render::RenderOptions FrameAll(const std::vector<Points>& shapes) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
  for (const Points& s : shapes) {
    for (Eigen::Index i = 0; i < s.rows(); ++i) {
      const Eigen::Vector2d p(s(i, 0), s(i, 1));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  render::RenderOptions o;
  o.fixed_centre = true;
  o.centre = (lo + hi) / 2;
  o.extent = std::max(0.40, (hi - lo).maxCoeff() + 0.04);  // meters, 2 cm margin each side
  return o;
}

}  // namespace

namespace {

using Rows = std::vector<std::pair<std::string, std::vector<std::string>>>;

// The meshes, the log, the Fig. 7 plot (the first two runs: one configuration with and
// without correction), the filmstrips and the outcomes' picture.
void WriteRunFiles(const std::vector<DemoRun>& runs, const Points& goal, const DemoOptions& options,
                   const fs::path& out) {
  const FoldOptions& o = options.fold;
  WriteGridMeshPly((out / "goal.ply").string(), goal);
  WriteGridMeshPly((out / "outcome_with.ply").string(), runs[0].result.outcome);
  WriteGridMeshPly((out / "outcome_without.ply").string(), runs[1].result.outcome);
  if (runs.size() > 2) WriteGridMeshPly((out / "outcome_paper.ply").string(), runs[2].result.outcome);
  nlohmann::json log = {{"manipulation", options.manipulation.ToString()},
                        {"with_correction", runs[0].log},
                        {"without_correction", runs[1].log}};
  if (runs.size() > 2) log["paper_pipeline"] = runs[2].log;
  AtomicWriteString((out / "log.json").string(), log.dump(2) + "\n");
  // the paper's row has its own trigger and a scale of its own: not in Fig. 7
  std::vector<ErrorSeries> series;
  for (size_t k = 0; k < 2; ++k) {
    series.push_back(SeriesOf(runs[k].result, runs[k].label, runs[k].color, runs[k].dashed));
  }
  render::WritePng((out / "errors.png").string(),
                   PlotErrors(series, o.controller.threshold,
                              "scenario " + correct::ToString(o.scenario) + ", estimate " +
                                  options.estimate_name));
  render::WritePng((out / "filmstrip_with.png").string(),
                   Filmstrip(runs[0].result, goal, 5, "with correction"));
  render::WritePng((out / "filmstrip_without.png").string(),
                   Filmstrip(runs[1].result, goal, 5, "without correction"));
  std::vector<Points> shown = {goal};
  for (const auto& r : runs) shown.push_back(r.result.outcome);
  render::RenderOptions rop = FrameAll(shown);
  rop.title = "goal";
  std::vector<cv::Mat> panels = {render::RenderMeshPanels(goal, rop)};
  for (const auto& r : runs) {
    rop.title = r.label;
    panels.push_back(render::RenderMeshPanels(r.result.outcome, rop));
  }
  render::WritePng((out / "outcomes.png").string(), render::Tile(panels));
}

// The numbers, one row per quantity and one column per run, for both reports.
Rows ResultRows(const std::vector<DemoRun>& runs) {
  Rows rows;
  auto row = [&](const std::string& name, auto cell) {
    std::vector<std::string> cells;
    for (size_t k = 0; k < runs.size(); ++k) cells.push_back(cell(runs[k]));
    rows.emplace_back(name, cells);
  };
  row("outcome error (cloth lengths)", [](const DemoRun& r) { return Fixed(r.log["outcome_error"], 4); });
  row("IoU with the goal (XY projection)", [](const DemoRun& r) { return Fixed(r.log["iou"], 3); });
  row("corrections", [](const DemoRun& r) { return std::to_string(r.result.corrections()); });
  row("correction time, mean / max (s)", [](const DemoRun& r) {
    if (r.result.corrections() == 0) return std::string("—");
    const auto times = r.result.correction_times();
    double mean = 0, max = 0;
    for (double t : times) max = std::max(max, t), mean += t / times.size();
    return Fixed(mean, 2) + " / " + Fixed(max, 2);
  });
  row("mean estimation error at the checks (cloth lengths)", [](const DemoRun& r) {
    const auto& checks = r.result.checks;
    if (checks.empty()) return std::string("n/a");
    double sum = 0;
    for (const auto& c : checks) sum += c.estimate_error;
    return Fixed(sum / checks.size(), 4);
  });
  return rows;
}

// What the report says about the runs: the scenario, each configuration in words.
struct DemoWords {
  std::string manipulation, scenario, scene, ours, papers;
  static constexpr const char* kFig7 =
      "Predicted error to the goal at each check, with and without correction (paper Fig. 7)";
};

DemoWords Words(const std::vector<DemoRun>& runs, const DemoOptions& options) {
  const FoldOptions& o = options.fold;
  DemoWords w;
  w.manipulation = options.manipulation.ToString();
  w.scenario = correct::ToString(o.scenario);
  if (w.scenario == "push") {
    w.scene = " (the table moves 3 cm along the fold direction from frame 10 to half the motion)";
  }
  w.ours = "estimate " + options.estimate_name + " (" + EstimateWords(o.estimate) +
           "); planner: " + PlannerWords(o) + "; trigger MSE > " + Plain(o.controller.threshold);
  if (runs.size() > 2) {
    const FoldOptions& p = runs[2].options;
    w.papers = "estimate rgbd (" + EstimateWords(EstimateKind::kRgbd) + "); planner: " +
               PlannerWords(p) + "; trigger MSE > " + Plain(p.controller.threshold);
    if (p.calibration != correct::Calibration::kOff) {
      w.papers += "; calibration " + correct::ToString(p.calibration) + " (docs/correction.md)";
    }
    if (p.optimizer.max_total_release_shift > 0) {
      w.papers += "; all corrections of the manipulation together move a release point at most " +
                  Plain(p.optimizer.max_total_release_shift) + " normalized units";
    }
    w.papers += ". The committed nets are less accurate than the paper's "
                "(docs/results/README.md).";
  }
  return w;
}

std::string Markdown(const std::vector<DemoRun>& runs, const Rows& rows, const DemoWords& w,
                     const std::string& models_dir, double wall) {
  std::ostringstream md;
  md << "# refold demo\n\n"
     << "Manipulation `" << w.manipulation << "` on the flat cloth; scenario **" << w.scenario
     << "**" << w.scene << ". The goal is the same fold simulated without disturbance; models `"
     << models_dir << "`.\n\n- **with / without correction**: " << w.ours << ".\n";
  if (runs.size() > 2) md << "- **paper's pipeline**: " << w.papers << "\n";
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
     << DemoWords::kFig7 << ":\n\n![errors](errors.png)\n\n"
     << "The fold with correction:\n\n![with](filmstrip_with.png)\n\n"
     << "The fold without correction:\n\n![without](filmstrip_without.png)\n";
  return md.str();
}

std::string Html(const std::vector<DemoRun>& runs, const Rows& rows, const DemoWords& w, double wall) {
  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>refold demo</title>"
       << "<style>body{font-family:sans-serif;max-width:1300px;margin:1em auto;padding:0 1em}"
       << "img{max-width:100%;height:auto;display:block}table{border-collapse:collapse}"
       << "td,th{border:1px solid #999;padding:4px 8px}td{text-align:right}"
       << "td:first-child{text-align:left}</style></head><body><h1>refold demo</h1>"
       << "<p>Manipulation <code>" << w.manipulation << "</code> on the flat cloth; scenario <b>"
       << w.scenario << "</b>" << w.scene
       << ". The goal is the same fold simulated without disturbance.</p><ul>"
       << "<li><b>with / without correction</b>: " << w.ours << ".</li>";
  if (runs.size() > 2) html << "<li><b>paper's pipeline</b>: " << w.papers << "</li>";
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
       << "<h2>" << DemoWords::kFig7 << "</h2><img src=\"errors.png\" alt=\"errors\">"
       << "<h2>The fold with correction</h2><img src=\"filmstrip_with.png\" alt=\"with\">"
       << "<h2>The fold without correction</h2><img src=\"filmstrip_without.png\" alt=\"without\">"
       << "</body></html>\n";
  return html.str();
}

}  // namespace

DemoSummary RunDemo(const DemoOptions& options, const std::string& out_dir) {
  const Stopwatch t0;
  const FoldOptions& o = options.fold;
  std::vector<DemoRun> runs(2);
  runs[0] = {"with correction", o, {}, {}, cv::Scalar(200, 80, 0), false};
  runs[1] = {"without correction", o, {}, {}, cv::Scalar(0, 0, 200), true};
  runs[0].options.controller.correct = true;
  runs[1].options.controller.correct = false;
  if (options.paper) {
    runs.push_back({"paper's pipeline, with correction", *options.paper, {}, {}, {}, false});
  }
  bool need_vtm = false;
  for (const auto& r : runs) need_vtm |= r.options.estimate == EstimateKind::kRgbd;
  Models models = Models::Load(options.models_dir, need_vtm);
  const Points start = FlatCloth();
  const Points goal = UndisturbedOutcome(start, options.manipulation, o);
  std::cerr << "demo: goal simulated\n";
  for (auto& r : runs) {
    std::cerr << "demo: folding, " << r.label << "...\n";
    r.result = Fold(models, start, options.manipulation, goal, r.options);
    r.log = FoldLog(r.result, goal, r.options);
  }
  const fs::path out(out_dir);
  WriteRunFiles(runs, goal, options, out);
  const double wall = t0.Seconds();
  const Rows rows = ResultRows(runs);
  const DemoWords words = Words(runs, options);
  AtomicWriteString((out / "report.md").string(), Markdown(runs, rows, words, options.models_dir, wall));
  AtomicWriteString((out / "report.html").string(), Html(runs, rows, words, wall));
  DemoSummary summary;
  for (const auto& r : runs) {
    summary.labels.push_back(r.label);
    summary.outcome_errors.push_back(r.log["outcome_error"].get<double>());
  }
  return summary;
}

}  // namespace refold::eval
