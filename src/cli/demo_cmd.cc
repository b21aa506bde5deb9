// `refold demo`: the system on an embedded default. A half fold of the flat cloth is disturbed by
// the table moving 3 cm along the fold direction (paper §VII-C scenario 3); the shape is
// estimated from rendered RGBD through perception, VtM and refinement; the fold runs with and
// without trajectory correction; a small report (Markdown + HTML with the pictures and numbers)
// is written. Uses the committed compact models (models/vtm, models/predictor).

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/ply.h"
#include "correct/fold.h"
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

void AddDemo(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "demo", "Fold under external interference with RGBD estimation, with and without "
              "trajectory correction; writes a report");
  struct Args {
    std::string models = correct::DefaultModelsDir(), out = "demo", estimate = "rgbd";
    std::string manipulation = "1 -1 1 1 -1.4 0", scenario = "push", optimizer = "cem";
    bool calibrate = false, reference = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--models", a->models, "folder with vtm/ and predictor/")->capture_default_str();
  cmd->add_option("--out", a->out, "report folder")->capture_default_str();
  cmd->add_option("--estimate", a->estimate, "rgbd | sim")->capture_default_str();
  cmd->add_option("--manipulation", a->manipulation, "the fold")->capture_default_str();
  cmd->add_option("--scenario", a->scenario, "none | slip | push")->capture_default_str();
  cmd->add_option("--optimizer", a->optimizer, "adam | cem")->capture_default_str();
  cmd->add_flag("--calibrate", a->calibrate,
                "remove the predictor's error on the initial plan (see refold fold --help)");
  cmd->add_flag("--reference", a->reference,
                "remove the predictor's error on a simulated rollout of the plan at every check "
                "(see refold fold --help)")
      ->excludes("--calibrate");
  cmd->callback([a]() {
    const auto t0 = std::chrono::steady_clock::now();
    correct::FoldOptions o;
    o.scenario = correct::ParseScenario(a->scenario);
    o.estimate = correct::ParseEstimateKind(a->estimate);
    o.optimizer.method = correct::ParseMethod(a->optimizer);
    o.calibration = correct::CalibrationFromFlags(a->calibrate, a->reference);
    const Manipulation m = Manipulation::Parse(a->manipulation);
    EnsureDirectory(a->out);
    nn::ApplyThreadingPolicy();
    correct::Models models =
        correct::Models::Load(a->models, o.estimate == correct::EstimateKind::kRgbd);
    const Points start = FlatCloth();
    // the goal: the same fold, undisturbed, open loop
    Model plain = BuildModel(o.material);
    const Points goal =
        correct::RunFold(plain, start, m, start, {}, o.controller, nullptr, nullptr).outcome;
    std::cerr << "demo: goal simulated; folding with correction...\n";
    correct::FoldOptions with = o, without = o;
    with.controller.correct = true;
    without.controller.correct = false;
    correct::FoldResult rw = correct::Fold(models, start, m, goal, with);
    std::cerr << "demo: ... and without\n";
    correct::FoldResult ro = correct::Fold(models, start, m, goal, without);
    const fs::path out(a->out);
    WriteGridMeshPly((out / "goal.ply").string(), goal);
    WriteGridMeshPly((out / "outcome_with.ply").string(), rw.outcome);
    WriteGridMeshPly((out / "outcome_without.ply").string(), ro.outcome);
    nlohmann::json lw = correct::FoldLog(rw, goal, with), lo = correct::FoldLog(ro, goal, without);
    WriteJsonFile((out / "log.json").string(),
                  {{"manipulation", m.ToString()}, {"with_correction", lw},
                   {"without_correction", lo}});
    WritePng((out / "errors.png").string(),
             correct::PlotErrors(
                 {correct::SeriesOf(rw, "with correction", cv::Scalar(200, 80, 0), false),
                  correct::SeriesOf(ro, "without correction", cv::Scalar(0, 0, 200), true)},
                 o.controller.threshold, "scenario " + a->scenario + ", estimate " + a->estimate));
    WritePng((out / "filmstrip_with.png").string(),
             correct::Filmstrip(rw, goal, 5, "with correction"));
    WritePng((out / "filmstrip_without.png").string(),
             correct::Filmstrip(ro, goal, 5, "without correction"));
    RenderOptions rop;
    rop.extent = 0.40;
    rop.fixed_centre = true;
    rop.title = "goal";
    cv::Mat g = RenderMeshPanels(goal, rop);
    rop.title = "with correction";
    cv::Mat w = RenderMeshPanels(rw.outcome, rop);
    rop.title = "without correction";
    cv::Mat n = RenderMeshPanels(ro.outcome, rop);
    WritePng((out / "outcomes.png").string(), Tile({g, w, n}));
    auto times = rw.correction_times();
    double tmax = 0, tsum = 0;
    for (double t : times) {
      tmax = std::max(tmax, t);
      tsum += t;
    }
    double est_err = 0;
    int est_n = 0;
    for (const auto& c : rw.checks) {
      if (c.estimate_error >= 0) {
        est_err += c.estimate_error;
        ++est_n;
      }
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::ostringstream md;
    md << "# refold demo\n\n"
       << "Manipulation `" << m.ToString() << "` on the flat cloth; scenario **" << a->scenario
       << "** (push: the table moves 3 cm along the fold direction from frame 10 to half the "
       << "motion); estimate **" << a->estimate << "**"
       << (o.estimate == correct::EstimateKind::kRgbd
               ? " (rendered RGBD -> GrabCut segmentation -> points -> voxels -> VtM + refinement "
                 "with the tracker)"
               : " (the simulator's mesh)")
       << "; optimizer " << a->optimizer << "; models `" << a->models << "`.\n"
       << "The goal is the same fold simulated without disturbance.\n\n"
       << "| | with correction | without correction |\n| --- | --- | --- |\n"
       << "| outcome error (cloth lengths) | " << Fixed(lw["outcome_error"], 4) << " | "
       << Fixed(lo["outcome_error"], 4) << " |\n"
       << "| IoU with the goal (XY projection) | " << Fixed(lw["iou"], 3) << " | "
       << Fixed(lo["iou"], 3) << " |\n"
       << "| corrections | " << rw.corrections() << " | 0 |\n\n"
       << "Correction time: mean " << Fixed(times.empty() ? 0 : tsum / times.size(), 3)
       << " s, max " << Fixed(tmax, 3) << " s. Mean estimation error at the checks: "
       << (est_n ? Fixed(est_err / est_n, 4) : std::string("n/a")) << " cloth lengths. "
       << "Total time " << Fixed(wall, 1) << " s.\n\n"
       << "![outcomes](outcomes.png)\n\n"
       << "Predicted error to the goal at each check (paper Fig. 7):\n\n![errors](errors.png)\n\n"
       << "![with](filmstrip_with.png)\n\n![without](filmstrip_without.png)\n";
    AtomicWriteString((out / "report.md").string(), md.str());
    std::ostringstream html;
    html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>refold demo</title></head>"
         << "<body style=\"font-family:sans-serif;max-width:1300px\"><h1>refold demo</h1>"
         << "<p>Manipulation <code>" << m.ToString() << "</code>, scenario <b>" << a->scenario
         << "</b>, estimate <b>" << a->estimate << "</b>, optimizer " << a->optimizer << ".</p>"
         << "<table border=1 cellpadding=4><tr><th></th><th>with correction</th><th>without</th>"
         << "</tr><tr><td>outcome error (cloth lengths)</td><td>" << Fixed(lw["outcome_error"], 4)
         << "</td><td>" << Fixed(lo["outcome_error"], 4) << "</td></tr><tr><td>IoU</td><td>"
         << Fixed(lw["iou"], 3) << "</td><td>" << Fixed(lo["iou"], 3)
         << "</td></tr><tr><td>corrections</td><td>" << rw.corrections()
         << "</td><td>0</td></tr></table><p>Correction time max " << Fixed(tmax, 3)
         << " s; total " << Fixed(wall, 1) << " s.</p>"
         << "<img src=\"outcomes.png\"><br><img src=\"errors.png\"><br>"
         << "<img src=\"filmstrip_with.png\"><br><img src=\"filmstrip_without.png\"></body></html>\n";
    AtomicWriteString((out / "report.html").string(), html.str());
    std::cout << "demo: outcome error " << Fixed(lw["outcome_error"], 4)
              << " with correction, " << Fixed(lo["outcome_error"], 4) << " without; report: "
              << fs::absolute(out / "report.html").string() << " (and report.md)\n";
  });
}

CommandRegistrar demo_registrar(5, AddDemo);

}  // namespace
}  // namespace refold::cli
