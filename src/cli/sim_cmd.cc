// `refold sim`: one manipulation in the cloth simulator, and `refold bench sim`.

#include <cmath>
#include <iostream>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/output_set.h"
#include "core/ply.h"
#include "data/sequence_io.h"
#include "render/render.h"
#include "sim/run.h"
#include "sim/step.h"

namespace refold::cli {
namespace {

nlohmann::json MaterialJson(const sim::Model& m) {
  const sim::Material& mat = m.material;
  return {{"name", mat.name},
          {"density", mat.density},
          {"stretch_compliance", mat.stretch_compliance},
          {"shear_compliance", mat.shear_compliance},
          {"bending_stiffness", mat.bending_stiffness},
          {"damping", mat.damping},
          {"table_friction", m.table_mu_k},
          {"cloth_friction", m.cloth_mu_k}};
}

nlohmann::json OptionsJson(const sim::SimOptions& o) {
  return {{"substeps", o.substeps},
          {"stretch_iterations", o.stretch_iterations},
          {"frame_time", o.frame_time},
          {"gravity", o.gravity},
          {"cloth_side", o.cloth_side},
          {"thickness", o.thickness},
          {"self_collision", o.self_collision},
          {"tether_slack", o.tether_slack},
          {"bending", sim::BendingModelName(o.bending)},
          {"bend_iterations", o.bend_iterations},
          {"strain_limit", o.strain_limit}};
}

struct SimArgs {  // the command's flags
  std::string manipulation, from, material = "default", push, out = ".";
  double friction = std::nan("");
  int substeps = sim::SimOptions{}.substeps;
  BendingFlags bending;
  double arc_height = manip::ArcOptions{}.height_scale;
  bool all_frames = false;
};

// The simulator's options the flags ask for.
sim::SimOptions SimOptionsOf(const SimArgs& a) {
  sim::SimOptions options;
  options.substeps = a.substeps;
  a.bending.ApplyTo(&options);
  if (!std::isnan(a.friction)) {
    if (!(a.friction >= 0) || !std::isfinite(a.friction)) {
      throw std::invalid_argument("--friction must be a finite number >= 0");
    }
    options.table_friction = a.friction;
  }
  return options;
}

// The run's arc and push the flags ask for.
sim::RunOptions RunOptionsOf(const SimArgs& a) {
  sim::RunOptions run;
  run.arc.height_scale = a.arc_height;
  if (!a.push.empty()) {
    std::vector<double> p = ParseNumbers(a.push, 4, "--push \"DX DY FROM TO\"");
    if (p[2] != std::floor(p[2]) || p[3] != std::floor(p[3]) || p[2] < 0 || p[3] <= p[2]) {
      throw InputError("--push: FROM and TO must be whole frame numbers with 0 <= FROM < TO");
    }
    run.push = {p[0], p[1]};
    run.push_from = static_cast<int>(p[2]);
    run.push_to = static_cast<int>(p[3]);
  }
  return run;
}

// summary.json: what was simulated, with which material and options, and how it went.
nlohmann::json SimSummary(const SimArgs& a, const manip::Manipulation& m, const sim::Model& model,
                          const sim::SimOptions& options, const sim::RunOptions& run,
                          const sim::RunResult& r, const Sequence& seq) {
  return {
      {"manipulation", m.ToArray()},
      {"frames", seq.frames()},
      {"motion_frames", r.motion_frames},
      {"settle_frames", run.arc.settle_frames},
      {"arc_height", run.arc.height_scale},
      {"simulated_s", (seq.frames() - 1) * options.frame_time},
      {"wall_s", r.wall_s},
      {"max_strain", r.max_strain},
      {"max_strain_limit", run.max_strain},
      {"overstretched", r.overstretched},
      {"material", MaterialJson(model)},
      {"sim_options", OptionsJson(options)},
      {"push", {run.push.x(), run.push.y(), run.push_from, run.push_to}},
      {"from", a.from.empty() ? "flat" : a.from},
      {"message", r.message}};
}

void RunSim(const SimArgs& a) {
  manip::Manipulation m = manip::Manipulation::Parse(a.manipulation);
  sim::Material material = sim::Material::Named(a.material);
  const sim::SimOptions options = SimOptionsOf(a);
  const sim::RunOptions run = RunOptionsOf(a);
  Points start = a.from.empty() ? FlatCloth(options.cloth_side) : ReadGridMeshPly(a.from);
  sim::Model model = sim::BuildModel(material, options);
  CheckOutputDirectory(a.out, "--out");

  sim::State state = sim::StateFromMesh(model, start);
  Sequence seq;
  sim::RunResult r = sim::RunManipulation(model, m, run, &state, &seq);
  Points final_mesh = state.Positions();

  const nlohmann::json summary = SimSummary(a, m, model, options, run, r, seq);
  OutputSet out;  // all files or none
  WriteGridMeshPly(out.Stage(a.out + "/final.ply"), final_mesh);
  render::RenderOptions ro;
  ro.title = "refold sim " + m.ToString();
  render::WritePng(out.Stage(a.out + "/final.png"), render::RenderMeshPanels(final_mesh, ro));
  data::WriteSequenceFile(out.Stage(a.out + "/frames.h5"), seq, summary);
  WriteJsonFile(out.Stage(a.out + "/summary.json"), summary);
  for (int f = 0; a.all_frames && f < seq.frames(); ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d.ply", f);
    WriteGridMeshPly(out.Stage(a.out + name), seq.Frame(f));
  }
  out.Commit();
  std::printf("%s\n%d frames (%.2f s simulated) in %.2f s wall; wrote %s/{final.ply,final.png,"
              "frames.h5,summary.json}%s\n",
              r.message.c_str(), seq.frames(), (seq.frames() - 1) * options.frame_time,
              r.wall_s, a.out.c_str(), a.all_frames ? " and frame_NNNN.ply" : "");
}

void AddSimCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sim", "Simulate one manipulation from the flat (or given) cloth and write its frames");
  auto a = std::make_shared<SimArgs>();
  cmd->add_option("--manipulation", a->manipulation,
                  "\"U1 V1 U2 V2 DX DY\": geodesic grasps, displacement in normalized units "
                  "(U2 V2 = nan nan: one hand)")
      ->required();
  cmd->add_option("--from", a->from, "start mesh (PLY, 32x32 grid, world frame, m); default flat");
  cmd->add_option("--material", a->material, "default, tshirt, sweater or swimsuit");
  cmd->add_option("--friction", a->friction,
                  "cloth-table friction coefficient (>= 0; default: the material's, 0.3)");
  cmd->add_option("--push", a->push,
                  "\"DX DY FROM TO\": the table moves DX DY meters in total, evenly over frames "
                  "[FROM, TO) of the manipulation (external interference)");
  cmd->add_option("--substeps", a->substeps, "XPBD substeps per frame")->check(CLI::Range(1, 1000));
  AddBendingOptions(cmd, &a->bending);
  AddArcHeightOption(cmd, &a->arc_height);
  cmd->add_option("--out", a->out, "output directory (created if missing)");
  cmd->add_flag("--all-frames", a->all_frames,
                "also write every frame as frame_NNNN.ply (frame 0: the start, frame f: after f "
                "frames' motions)");
  cmd->callback([a] { RunSim(*a); });
}

void AddSimBench(CLI::App& app) {
  CLI::App* bench = Group(app, "bench", "Speed measurements");
  auto* cmd = bench->add_subcommand(
      "sim", "Frames per second of the dual-handed half fold -1 -1 -1 1 1.4 0 on one thread");
  auto json = std::make_shared<bool>(false);
  auto repeats = std::make_shared<int>(3);
  auto bending = std::make_shared<BendingFlags>();
  cmd->add_flag("--json", *json, "print JSON");
  AddBendingOptions(cmd, bending.get());
  cmd->add_option("--repeats", *repeats, "runs; the fastest counts")->check(CLI::PositiveNumber);
  cmd->callback([json, repeats, bending] {
    sim::SimOptions options;
    bending->ApplyTo(&options);
    sim::Model model = sim::BuildModel(sim::Material{}, options);
    manip::Manipulation m = manip::Manipulation::Parse("-1 -1 -1 1 1.4 0");
    // The machine is shared: thread CPU time measures this thread's work whatever else runs;
    // wall time is reported beside it.
    double best = 1e30, best_wall = 1e30;
    int frames = 0;
    for (int k = 0; k < *repeats; ++k) {
      sim::State s = sim::StateFromMesh(model, FlatCloth());
      Sequence seq;
      Stopwatch t0;
      double c0 = ThreadCpuSeconds();
      sim::RunManipulation(model, m, sim::RunOptions{}, &s, &seq);
      best = std::min(best, ThreadCpuSeconds() - c0);
      best_wall = std::min(
          best_wall, t0.Seconds());
      frames = seq.frames() - 1;
    }
    double fps = frames / best;
    if (*json) {
      nlohmann::json j = {{"benchmark", "sim"},
                          {"manipulation", "-1 -1 -1 1 1.4 0"},
                          {"frames", frames},
                          {"substeps", model.options.substeps},
                          {"bending", sim::BendingModelName(model.options.bending)},
                          {"bend_iterations", model.options.bend_iterations},
                          {"strain_limit", model.options.strain_limit},
                          {"self_collision", model.options.self_collision},
                          {"cpu_s", best},
                          {"wall_s", best_wall},
                          {"frames_per_second", fps},
                          {"frames_per_second_wall", frames / best_wall}};
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("sim: %d frames in %.3f s of one thread's CPU time: %.0f frames/s (wall %.0f "
                  "frames/s; %d substeps, self-collision %s)\n",
                  frames, best, fps, frames / best_wall, model.options.substeps,
                  model.options.self_collision ? "on" : "off");
    }
  });
}

CommandRegistrar reg(30, [](CLI::App& app) {
  AddSimCommand(app);
  AddSimBench(app);
});

}  // namespace
}  // namespace refold::cli
