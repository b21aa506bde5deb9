// `refold bench soak`: random manipulations through the simulator on every material and
// scenario, checked for NaNs, explosions and slow frames (docs/reliability.md).

#include <cstdio>
#include <iostream>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "eval/soak.h"

namespace refold::cli {
namespace {

void AddBenchSoak(CLI::App& app) {
  CLI::App* bench = Group(app, "bench", "Measure speed on this machine");
  auto* cmd = bench->add_subcommand(
      "soak", "Random manipulations on every material and scenario: NaNs, explosions, slowest "
              "frame (the report's nan and explosions say whether it passed)");
  struct Args {
    eval::SoakOptions soak;
    BendingFlags bending;
    std::string out;
    bool json = false, progress = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--manipulations", a->soak.manipulations,
                  "manipulations in all, spread over materials x scenarios")
      ->check(CLI::Range(1, 100000000));
  cmd->add_option("--cpu-seconds", a->soak.cpu_seconds,
                  "stop drawing manipulations after this much CPU time (0: run all N)")
      ->check(CLI::Range(0.0, 1e7));
  cmd->add_option("--seed", a->soak.seed, "random seed (block b draws from Rng(seed, b))");
  cmd->add_option("--per-cloth", a->soak.manipulations_per_cloth,
                  "manipulations from one flat cloth, as in a dataset sequence")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--explosion-strain", a->soak.explosion_strain,
                  "stretch strain over which a frame counts as an explosion")
      ->check(CLI::Range(1e-12, 1e6));
  AddBendingOptions(cmd, &a->bending);
  cmd->add_option("--out", a->out, "report prefix: writes PREFIX.json and PREFIX.md");
  cmd->add_flag("--json", a->json, "print the JSON report");
  cmd->add_flag("--progress", a->progress, "a line on stderr every 1 % of the manipulations");
  cmd->callback([a] {
    a->bending.ApplyTo(&a->soak.sim);
    if (!a->out.empty()) EnsureParentDirectory(a->out);
    const int step = std::max(1, a->soak.manipulations / 100);
    auto progress = [&](int done, int total) {
      if (a->progress && (done % step == 0 || done == total)) {
        std::fprintf(stderr, "soak: %d / %d manipulations\n", done, total);
      }
    };
    const eval::SoakReport r = eval::RunSoak(a->soak, progress);
    const nlohmann::json j = r.ToJson();
    if (!a->out.empty()) {
      WriteJsonFile(a->out + ".json", j);
      AtomicWriteString(a->out + ".md", r.ToMarkdown());
    }
    if (a->json) {
      std::cout << j.dump(2) << "\n";
    } else {
      const eval::SoakCase& s = r.Slowest();
      std::printf("soak: %d manipulations, %d frames in %.0f s of CPU, %.0f s wall (%.2f "
                  "manipulations per CPU second): %d NaN, %d explosions; slowest frame %.1f ms "
                  "(%s, %s, %s)\n",
                  r.Manipulations(), r.Frames(), r.cpu_s, r.wall_s,
                  r.cpu_s > 0 ? r.Manipulations() / r.cpu_s : 0.0, r.Nan(), r.Explosions(),
                  1e3 * s.slowest_frame_s, s.material.c_str(), s.scenario.c_str(),
                  s.slowest_manipulation.c_str());
    }
  });
}

CommandRegistrar reg(95, AddBenchSoak);

}  // namespace
}  // namespace refold::cli
