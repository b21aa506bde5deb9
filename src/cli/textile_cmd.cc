// `refold bench cantilever|drape|stretch`: the fabric labs' textile tests on the simulated cloth
// (sim/textile.h, docs/materials.md "Textile tests").

#include <cmath>
#include <iostream>

#include "cli/command.h"
#include "core/error.h"
#include "sim/textile.h"

namespace refold::cli {
namespace {

struct TextileArgs {
  std::vector<std::string> materials;  // empty: every preset
  std::string bending = BendingModelName(SimOptions{}.bending);
  int substeps = SimOptions{}.substeps;
  int bend_iterations = SimOptions{}.bend_iterations;
  int frames = sim::SettleOptions{}.frames;
  bool json = false;
};

// The flags every textile test takes.
std::shared_ptr<TextileArgs> AddTextileFlags(CLI::App* cmd) {
  auto a = std::make_shared<TextileArgs>();
  cmd->add_option("--material", a->materials,
                  "preset(s) to test: default, tshirt, sweater, swimsuit (default: all four)");
  cmd->add_option("--bending", a->bending, "bending model: isometric or springs");
  cmd->add_option("--substeps", a->substeps, "XPBD substeps per frame")->check(CLI::Range(1, 1000));
  cmd->add_option("--bend-iterations", a->bend_iterations, "sweeps over the bending constraints per substep")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--frames", a->frames, "frames settled before measuring (0.04 s each)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--json", a->json, "print JSON");
  return a;
}

SimOptions OptionsFrom(const TextileArgs& a) {
  SimOptions o;
  o.bending = ParseBendingModel(a.bending);
  o.substeps = a.substeps;
  o.bend_iterations = a.bend_iterations;
  return o;
}

std::vector<Material> MaterialsFrom(const TextileArgs& a) {
  std::vector<Material> out;
  for (const std::string& name : a.materials.empty() ? Material::Names() : a.materials) {
    out.push_back(Material::Named(name));
  }
  return out;
}

sim::SettleOptions SettleFrom(const TextileArgs& a) {
  sim::SettleOptions s;
  s.frames = a.frames;
  return s;
}

nlohmann::json Header(const char* name, const TextileArgs& a) {
  return {{"benchmark", name}, {"bending", a.bending}, {"substeps", a.substeps},
          {"bend_iterations", a.bend_iterations},

          {"settle_frames", a.frames}};
}

void AddCantilever(CLI::App* bench) {
  auto* cmd = bench->add_subcommand(
      "cantilever",
      "Cantilever bending length (ASTM D1388) of each material against (B / (density g))^(1/3)");
  auto a = AddTextileFlags(cmd);
  cmd->callback([a] {
    SimOptions o = OptionsFrom(*a);
    nlohmann::json j = Header("cantilever", *a), rows = nlohmann::json::array();
    for (const Material& m : MaterialsFrom(*a)) {
      sim::CantileverResult r = sim::Cantilever(m, o, SettleFrom(*a));
      double ratio = r.bending_length_m / r.expected_bending_length_m;
      rows.push_back({{"material", m.name},
                      {"bending_length_m", std::isnan(r.bending_length_m) ? nlohmann::json()
                                                                           : nlohmann::json(r.bending_length_m)},
                      {"expected_bending_length_m", r.expected_bending_length_m},
                      {"ratio", std::isnan(ratio) ? nlohmann::json() : nlohmann::json(ratio)},
                      {"overhang_m", r.overhang_m},
                      {"droop_deg", r.droop_deg},
                      {"max_speed", r.max_speed}});
      if (!a->json) {
        std::printf("%-9s bending length %.2f cm, expected %.2f cm (ratio %.2f)\n", m.name.c_str(),
                    100 * r.bending_length_m, 100 * r.expected_bending_length_m, ratio);
      }
    }
    j["materials"] = rows;
    if (a->json) std::cout << j.dump(2) << "\n";
  });
}

void AddDrape(CLI::App* bench) {
  auto* cmd = bench->add_subcommand(
      "drape", "Drape coefficient (Cusick, ISO 9073-9) of each material on a disc 0.6 x its side");
  auto a = AddTextileFlags(cmd);
  cmd->callback([a] {
    SimOptions o = OptionsFrom(*a);
    nlohmann::json j = Header("drape", *a), rows = nlohmann::json::array();
    for (const Material& m : MaterialsFrom(*a)) {
      sim::DrapeResult r = sim::Drape(m, o, SettleFrom(*a));
      double c = std::cbrt(m.bending_stiffness / (m.density * o.gravity));
      rows.push_back({{"material", m.name},
                      {"drape_coefficient", r.drape_coefficient},
                      {"projected_area_m2", r.projected_area_m2},
                      {"disc_radius_m", r.disc_radius_m},
                      {"bending_length_m", c},
                      {"max_speed", r.max_speed}});
      if (!a->json) {
        std::printf("%-9s drape coefficient %.3f (bending length %.2f cm)\n", m.name.c_str(),
                    r.drape_coefficient, 100 * c);
      }
    }
    j["materials"] = rows;
    if (a->json) std::cout << j.dump(2) << "\n";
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
    SimOptions o = OptionsFrom(*a);
    nlohmann::json j = Header("stretch", *a), rows = nlohmann::json::array();
    j["load_n"] = *load;
    for (const Material& m : MaterialsFrom(*a)) {
      sim::StretchResult r = sim::HangingStrip(m, o, *load, SettleFrom(*a));
      rows.push_back({{"material", m.name},
                      {"strain", r.strain},
                      {"expected_strain", r.expected_strain},
                      {"ratio", r.strain / r.expected_strain},
                      {"max_speed", r.max_speed}});
      if (!a->json) {
        std::printf("%-9s strain %.3f %%, expected %.3f %% (ratio %.1f)\n", m.name.c_str(),
                    100 * r.strain, 100 * r.expected_strain, r.strain / r.expected_strain);
      }
    }
    j["materials"] = rows;
    if (a->json) std::cout << j.dump(2) << "\n";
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
