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

}  // namespace

DemoSummary RunDemo(const DemoOptions& options, const std::string& out_dir) {
const Stopwatch t0;
const FoldOptions& o = options.fold;
const double threshold = o.controller.threshold;
const std::string& estimate = options.estimate_name;
const std::string scenario = correct::ToString(o.scenario);
const Manipulation& m = options.manipulation;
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
  // the goal: the same fold, undisturbed, open loop
  Model plain = BuildModel(o.material);
  const Points goal =
      correct::RunFold(plain, start, m, start, {}, o.controller, nullptr, nullptr,
                       nullptr).outcome;
  std::cerr << "demo: goal simulated\n";
  for (auto& r : runs) {
    std::cerr << "demo: folding, " << r.label << "...\n";
    r.result = Fold(models, start, m, goal, r.options);
    r.log = FoldLog(r.result, goal, r.options);
  }
  const fs::path out(out_dir);
  WriteGridMeshPly((out / "goal.ply").string(), goal);
  WriteGridMeshPly((out / "outcome_with.ply").string(), runs[0].result.outcome);
  WriteGridMeshPly((out / "outcome_without.ply").string(), runs[1].result.outcome);
  if (runs.size() > 2) WriteGridMeshPly((out / "outcome_paper.ply").string(), runs[2].result.outcome);
  nlohmann::json log = {{"manipulation", m.ToString()},
                        {"with_correction", runs[0].log},
                        {"without_correction", runs[1].log}};
  if (runs.size() > 2) log["paper_pipeline"] = runs[2].log;
  AtomicWriteString((out / "log.json").string(), log.dump(2) + "\n");
  // Fig. 7 compares the two runs of one configuration (the paper's row has its own trigger
  // and a scale of its own)
  std::vector<ErrorSeries> series;
  for (size_t k = 0; k < 2; ++k) {
    series.push_back(SeriesOf(runs[k].result, runs[k].label, runs[k].color, runs[k].dashed));
  }
  WritePng((out / "errors.png").string(),
           PlotErrors(series, o.controller.threshold,
                               "scenario " + scenario + ", estimate " + estimate));
  WritePng((out / "filmstrip_with.png").string(),
           Filmstrip(runs[0].result, goal, 5, "with correction"));
  WritePng((out / "filmstrip_without.png").string(),
           Filmstrip(runs[1].result, goal, 5, "without correction"));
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
    const auto& checks = r.result.checks;
    double sum = 0;
    for (const auto& c : checks) sum += c.estimate_error;
    if (!checks.empty()) st.est = sum / checks.size();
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
                           Plain(threshold);
  const std::string papers =
      runs.size() > 2 ? "estimate rgbd (" + EstimateWords(EstimateKind::kRgbd) +
                            "); planner: " + PlannerWords(runs[2].options) +
                            "; trigger MSE > " + Plain(runs[2].options.controller.threshold) +
                            ". The compact nets are far less accurate than the paper's "
                            "(docs/results/README.md)."
                      : std::string();
  const std::string fig7 =
      "Predicted error to the goal at each check, with and without correction (paper Fig. 7)";
  std::ostringstream md;
  md << "# refold demo\n\n"
     << "Manipulation `" << m.ToString() << "` on the flat cloth; scenario **" << scenario
     << "**" << (scenario == "push" ? " (" + scene + ")" : std::string())
     << ". The goal is the same fold simulated without disturbance; models `" << options.models_dir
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
       << scenario << "</b>" << (scenario == "push" ? " (" + scene + ")" : std::string())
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
  DemoSummary summary;
  for (const auto& r : runs) {
    summary.labels.push_back(r.label);
    summary.outcome_errors.push_back(r.log["outcome_error"].get<double>());
  }
  return summary;
}

}  // namespace refold::eval
