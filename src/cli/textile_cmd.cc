// `refold bench cantilever|drape|stretch`: the fabric labs' textile tests on the simulated cloth
// (sim/textile.h, docs/materials.md "Textile tests").

#include <cmath>
#include <functional>
#include <iostream>

#include "cli/command.h"
#include "core/error.h"
#include "sim/textile.h"

namespace refold::cli {
namespace {

struct TextileArgs {
  std::vector<std::string> materials;  // empty: every preset
  BendingFlags bending;
  int substeps = sim::SimOptions{}.substeps;
  int frames = sim::SettleOptions{}.frames;
  bool json = false;
};

// The flags every textile test takes.
std::shared_ptr<TextileArgs> AddTextileFlags(CLI::App* cmd) {
  auto a = std::make_shared<TextileArgs>();
  cmd->add_option("--material", a->materials,
                  "preset(s) to test: default, tshirt, sweater, swimsuit (default: all four)");
  AddBendingOptions(cmd, &a->bending);
  cmd->add_option("--substeps", a->substeps, "XPBD substeps per frame")->check(CLI::Range(1, 1000));
  cmd->add_option("--frames", a->frames, "frames settled before measuring (0.04 s each)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--json", a->json, "print JSON");
  return a;
}

// Runs `test` (material, options, settle) -> {its JSON row, its line of text} on each material
// the flags name, and prints the rows as JSON (with `extra` in the header) or the lines.
using TextileTest = std::function<std::pair<nlohmann::json, std::string>(
    const sim::Material&, const sim::SimOptions&, const sim::SettleOptions&)>;
void RunPerMaterial(const char* name, const TextileArgs& a, const TextileTest& test,
                    const nlohmann::json& extra = nlohmann::json::object()) {
  sim::SimOptions o;
  a.bending.ApplyTo(&o);
  o.substeps = a.substeps;
  sim::SettleOptions settle;
  settle.frames = a.frames;
  std::vector<sim::Material> materials;  // all parsed before any test runs
  for (const std::string& m : a.materials.empty() ? sim::Material::Names() : a.materials) {
    materials.push_back(sim::Material::Named(m));
  }
  nlohmann::json j = {{"benchmark", name},
                      {"bending", sim::BendingModelName(o.bending)},
                      {"substeps", o.substeps},
                      {"bend_iterations", o.bend_iterations},
                      {"strain_limit", o.strain_limit},
                      {"settle_frames", settle.frames}};
  j.update(extra);
  nlohmann::json rows = nlohmann::json::array();
  for (const sim::Material& m : materials) {
    auto [row, line] = test(m, o, settle);
    row["material"] = m.name;
    rows.push_back(row);
    if (!a.json) std::printf("%-9s %s\n", m.name.c_str(), line.c_str());
  }
  j["materials"] = rows;
  if (a.json) std::cout << j.dump(2) << "\n";
}

// JSON null for NaN (a cantilever that never reached 41.5 degrees).
nlohmann::json NumberOrNull(double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); }

std::string Format(const char* format, double a, double b = 0, double c = 0) {
  char text[160];
  std::snprintf(text, sizeof text, format, a, b, c);
  return text;
}

void AddCantilever(CLI::App* bench) {
  auto* cmd = bench->add_subcommand(
      "cantilever",
      "Cantilever bending length (ASTM D1388) of each material against (B / (density g))^(1/3)");
  auto a = AddTextileFlags(cmd);
  cmd->callback([a] {
    RunPerMaterial(
        "cantilever", *a,
        [](const sim::Material& m, const sim::SimOptions& o, const sim::SettleOptions& settle) {
          sim::CantileverResult r = sim::Cantilever(m, o, settle);
          const double ratio = r.bending_length_m / r.expected_bending_length_m;
          nlohmann::json row = {{"bending_length_m", NumberOrNull(r.bending_length_m)},
                                {"expected_bending_length_m", r.expected_bending_length_m},
                                {"ratio", NumberOrNull(ratio)},
                                {"overhang_m", r.overhang_m},
                                {"droop_deg", r.droop_deg},
                                {"max_speed", r.max_speed}};
          return std::make_pair(
              row, Format("bending length %.2f cm, expected %.2f cm (ratio %.2f)",
                          100 * r.bending_length_m, 100 * r.expected_bending_length_m, ratio));
        });
  });
}

void AddDrape(CLI::App* bench) {
  auto* cmd = bench->add_subcommand(
      "drape", "Drape coefficient (Cusick, ISO 9073-9) of each material on a disc 0.6 x its side");
  auto a = AddTextileFlags(cmd);
  cmd->callback([a] {
    RunPerMaterial(
        "drape", *a,
        [](const sim::Material& m, const sim::SimOptions& o, const sim::SettleOptions& settle) {
          sim::DrapeResult r = sim::Drape(m, o, settle);
          const double c = sim::BendingLength(m, o.gravity);
          nlohmann::json row = {{"drape_coefficient", r.drape_coefficient},
                                {"projected_area_m2", r.projected_area_m2},
                                {"disc_radius_m", r.disc_radius_m},
                                {"bending_length_m", c},
                                {"max_speed", r.max_speed}};
          return std::make_pair(row, Format("drape coefficient %.3f (bending length %.2f cm)",
                                            r.drape_coefficient, 100 * c));
        });
  });
}

void AddStretch(CLI::App* bench) {
  auto* cmd = bench->add_subcommand(
      "stretch", "Strain of each material hanging from its top edge with a load on its bottom edge");
  auto a = AddTextileFlags(cmd);
  auto load = std::make_shared<double>(1.0);
  cmd->add_option("--load", *load, "load on the bottom edge, N (default 1)")
      ->check(CLI::Range(0.0, 100.0));
  cmd->callback([a, load] {
    const double newtons = *load;
    RunPerMaterial("stretch", *a,
                   [newtons](const sim::Material& m, const sim::SimOptions& o,
                             const sim::SettleOptions& settle) {
                     sim::StretchResult r = sim::HangingStrip(m, o, newtons, settle);
                     const double ratio = r.strain / r.expected_strain;
                     nlohmann::json row = {{"strain", r.strain},
                                           {"expected_strain", r.expected_strain},
                                           {"ratio", ratio},
                                           {"max_speed", r.max_speed}};
                     return std::make_pair(row,
                                           Format("strain %.3f %%, expected %.3f %% (ratio %.1f)",
                                                  100 * r.strain, 100 * r.expected_strain, ratio));
                   },
                   {{"load_n", newtons}});
  });
}

CommandRegistrar reg(31, [](CLI::App& app) {
  CLI::App* bench = Group(app, "bench", "Speed measurements");
  AddCantilever(bench);
  AddDrape(bench);
  AddStretch(bench);
});

}  // namespace
}  // namespace refold::cli
