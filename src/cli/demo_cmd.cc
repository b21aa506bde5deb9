// `refold demo`: the system on an embedded default. A corner fold of the flat cloth is disturbed
// by the table moving 3 cm along the fold direction (paper §VII-C scenario 3); the shape is
// estimated from rendered RGBD (perception, then the robot's simulator fitted to the points:
// `rgbd-model`); the simulator planner corrects at a trigger of 0.001; the fold runs with and
// without correction, and once more through the paper's pipeline with the compact nets (VtM,
// learned predictor, Adam, trigger 0.003); a small report (Markdown + HTML with the pictures and
// numbers) is written (eval/demo.h). Uses the committed compact models (models/vtm,
// models/predictor).

#include <filesystem>
#include <iomanip>
#include <iostream>

#include "cli/command.h"
#include "cli/pipeline.h"
#include "core/atomic_file.h"
#include "eval/demo.h"
#include "nn/threading.h"

namespace refold::cli {
namespace {
namespace fs = std::filesystem;

void AddDemo(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "demo", "Fold under external interference with RGBD estimation, with and without "
              "trajectory correction, and once through the paper's pipeline; writes a report");
  struct Args {
    PipelineArgs pipe;
    std::string models = eval::DefaultModelsDir(), out = "demo";
    std::string manipulation = "1 1 nan nan -1.6 -0.4", scenario = "push";
    bool skip_paper = false;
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
  cmd->callback([a, cmd]() {
    ResolvePipeline(*cmd, &a->pipe);
    eval::FoldOptions o;
    ApplyPipeline(a->pipe.chosen, &o);
    o.scenario = correct::ParseScenario(a->scenario);
    o.Validate();
    eval::DemoOptions d;
    d.manipulation = manip::Manipulation::Parse(a->manipulation);
    d.fold = o;
    d.estimate_name = a->pipe.chosen.estimate;
    d.models_dir = a->models;
    if (!a->skip_paper) {
      eval::FoldOptions paper;
      ApplyPipeline(PipelineNamed("paper"), &paper);
      paper.scenario = o.scenario;
      d.paper = paper;
    }
    EnsureDirectory(a->out);
    nn::ApplyThreadingPolicy();
    const eval::DemoSummary sum = eval::RunDemo(d, a->out);
    std::cout << "demo: outcome error " << std::fixed << std::setprecision(4)
              << sum.outcome_errors[0] << " with correction, " << sum.outcome_errors[1]
              << " without";
    if (sum.outcome_errors.size() > 2) {
      std::cout << ", " << sum.outcome_errors[2] << " by the paper's pipeline";
    }
    std::cout << "; report: " << fs::absolute(fs::path(a->out) / "report.html").string()
              << " (and report.md)\n";
  });
}

CommandRegistrar demo_registrar(5, AddDemo);

}  // namespace
}  // namespace refold::cli
