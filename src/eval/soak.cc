#include "eval/soak.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "core/clock.h"
#include "core/error.h"
#include "core/rng.h"
#include "correct/scenario.h"
#include "data/generate.h"
#include "manip/manipulation.h"
#include "sim/model.h"
#include "sim/run.h"
#include "sim/state.h"
#include "sim/step.h"

namespace refold::eval {
namespace {

constexpr int kMaxDraws = 50;  // draws per manipulation before a block gives up (as generate)
constexpr size_t kMaxFailureLines = 20;

// What one manipulation did.
enum class Outcome { kOk, kNan, kExplosion };

// Runs `m` from `state` in `scenario`, frame by frame, tallying into `c`.
Outcome RunOne(const sim::Model& model, correct::Scenario scenario, const manip::Manipulation& m,
               const manip::Trajectory& t, const SoakOptions& options, sim::State* state,
               SoakCase* c) {
  const correct::Disturbance d = correct::MakeDisturbance(scenario, m, t.motion_frames);
  for (int h = 0; h < t.hands; ++h) sim::Grasp(model, state, h, t.grasp_vertex[h]);
  const int total = t.TotalFrames();
  Outcome outcome = Outcome::kOk;
  const double overstretch = sim::RunOptions{}.max_strain;
  bool overstretched = false;
  for (int f = 0; f < total; ++f) {
    if (f == t.motion_frames) {
      for (int h = 0; h < 2; ++h) sim::Release(state, h);
    }
    const double start = ThreadCpuSeconds();
    try {
      sim::StepFrame(model, state, t.motions[f], d.TableMotion(f));
    } catch (const ComputeError& e) {
      if (c->failures.size() < kMaxFailureLines) {
        c->failures.push_back(m.ToString() + " frame " + std::to_string(f) + ": " + e.what());
      }
      return Outcome::kNan;
    }
    const double s = ThreadCpuSeconds() - start;
    ++c->frames;
    if (s > c->slowest_frame_s) {
      c->slowest_frame_s = s;
      c->slowest_manipulation = m.ToString();
    }
    if (f < t.motion_frames && sim::GripperStrain(model, *state) > overstretch)
      overstretched = true;
    const double strain = sim::MaxStretchStrain(model, *state);
    c->max_strain = std::max(c->max_strain, strain);
    if (outcome == Outcome::kOk && strain > options.explosion_strain) {
      outcome = Outcome::kExplosion;
      if (c->failures.size() < kMaxFailureLines) {
        c->failures.push_back(m.ToString() + " frame " + std::to_string(f) + ": stretch strain " +
                              std::to_string(strain));
      }
    }
  }
  for (int h = 0; h < 2; ++h) sim::Release(state, h);
  if (overstretched) ++c->overstretched;
  return outcome;
}

// One count summed over every case.
int Total(const std::vector<SoakCase>& cases, int SoakCase::*count) {
  int n = 0;
  for (const auto& c : cases) n += c.*count;
  return n;
}

}  // namespace

void SoakOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("--" + m); };
  if (manipulations < 1) fail("manipulations must be >= 1");
  if (!(cpu_seconds >= 0) || !std::isfinite(cpu_seconds)) fail("cpu-seconds must be >= 0");
  if (manipulations_per_cloth < 1) fail("per-cloth must be >= 1");
  if (!(explosion_strain > 0) || !std::isfinite(explosion_strain)) {
    fail("explosion-strain must be > 0");
  }
}

int SoakReport::Manipulations() const { return Total(cases, &SoakCase::manipulations); }
int SoakReport::Frames() const { return Total(cases, &SoakCase::frames); }
int SoakReport::Nan() const { return Total(cases, &SoakCase::nan); }
int SoakReport::Explosions() const { return Total(cases, &SoakCase::explosions); }
const SoakCase& SoakReport::Slowest() const {
  return *std::max_element(cases.begin(), cases.end(), [](const SoakCase& a, const SoakCase& b) {
    return a.slowest_frame_s < b.slowest_frame_s;
  });
}

nlohmann::json SoakReport::ToJson() const {
  nlohmann::json j;
  j["benchmark"] = "soak";
  j["options"] = {{"manipulations", options.manipulations},
                  {"seed", options.seed},
                  {"manipulations_per_cloth", options.manipulations_per_cloth},
                  {"explosion_strain", options.explosion_strain},
                  {"cpu_seconds", options.cpu_seconds},
                  {"bending", sim::BendingModelName(options.sim.bending)},
                  {"bend_iterations", options.sim.bend_iterations},
                  {"strain_limit", options.sim.strain_limit}};
  j["manipulations"] = Manipulations();
  j["frames"] = Frames();
  j["nan"] = Nan();
  j["explosions"] = Explosions();
  j["wall_s"] = wall_s;
  j["cpu_s"] = cpu_s;
  j["manipulations_per_cpu_second"] = cpu_s > 0 ? Manipulations() / cpu_s : 0.0;
  const SoakCase& s = Slowest();
  j["slowest_frame"] = {{"seconds", s.slowest_frame_s},
                        {"material", s.material},
                        {"scenario", s.scenario},
                        {"manipulation", s.slowest_manipulation}};
  auto& cs = j["cases"] = nlohmann::json::array();
  for (const auto& c : cases) {
    cs.push_back({{"material", c.material},
                  {"scenario", c.scenario},
                  {"manipulations", c.manipulations},
                  {"frames", c.frames},
                  {"nan", c.nan},
                  {"explosions", c.explosions},
                  {"unplannable", c.unplannable},
                  {"overstretched", c.overstretched},
                  {"max_strain", c.max_strain},
                  {"slowest_frame_s", c.slowest_frame_s},
                  {"slowest_manipulation", c.slowest_manipulation},
                  {"failures", c.failures}});
  }
  return j;
}

std::string SoakReport::ToMarkdown() const {
  std::ostringstream s;
  char line[512];
  s << "# Simulator soak\n\n";
  std::snprintf(line, sizeof line,
                "%d random manipulations (seed %llu, %d per cloth), %d frames in %.0f s of CPU "
                "(%.0f s wall): %d NaN, %d explosions (stretch strain over %.2f); slowest frame "
                "%.1f ms.\n\n",
                Manipulations(), static_cast<unsigned long long>(options.seed),
                options.manipulations_per_cloth, Frames(), cpu_s, wall_s, Nan(), Explosions(),
                options.explosion_strain, 1e3 * Slowest().slowest_frame_s);
  s << line;
  s << "| material | scenario | manipulations | frames | NaN | explosions | overstretched | "
       "unplannable | max strain | slowest frame, ms |\n"
       "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& c : cases) {
    std::snprintf(line, sizeof line, "| %s | %s | %d | %d | %d | %d | %d | %d | %.4f | %.1f |\n",
                  c.material.c_str(), c.scenario.c_str(), c.manipulations, c.frames, c.nan,
                  c.explosions, c.overstretched, c.unplannable, c.max_strain,
                  1e3 * c.slowest_frame_s);
    s << line;
  }
  for (const auto& c : cases) {
    for (const auto& f : c.failures) s << "\n- " << c.material << " / " << c.scenario << ": " << f;
  }
  if (Nan() + Explosions() > 0) s << "\n";
  return s.str();
}

SoakReport RunSoak(const SoakOptions& options, const std::function<void(int, int)>& progress) {
  options.Validate();
  SoakReport report;
  report.options = options;
  const std::vector<std::string> materials = sim::Material::Names();
  const std::vector<correct::Scenario> scenarios = correct::AllScenarios();
  std::vector<sim::Model> models;
  for (const auto& name : materials) {
    for (correct::Scenario sc : scenarios) {
      models.push_back(correct::ScenarioModel(sc, sim::Material::Named(name),
                                              correct::ScenarioOptions{}, options.sim));
      SoakCase c;
      c.material = name;
      c.scenario = correct::ToString(sc);
      report.cases.push_back(c);
    }
  }
  const int cases = static_cast<int>(report.cases.size());
  const data::GenerateOptions draw;  // the generator's displacement range, corners and arc
  manip::ArcOptions arc;
  arc.speed = draw.speed;
  arc.height_scale = draw.arc_height;
  const Stopwatch start;
  const double cpu_start = ThreadCpuSeconds();
  auto out_of_time = [&] {
    return options.cpu_seconds > 0 && ThreadCpuSeconds() - cpu_start >= options.cpu_seconds;
  };
  int done = 0;
  // Block b: manipulations_per_cloth manipulations from a flat cloth in case b % cases.
  for (int b = 0; done < options.manipulations && !out_of_time(); ++b) {
    const int k = b % cases;
    const sim::Model& model = models[k];
    const correct::Scenario scenario = scenarios[k % scenarios.size()];
    SoakCase& c = report.cases[k];
    Rng rng(options.seed, static_cast<uint64_t>(b));
    const int n = std::min(options.manipulations_per_cloth, options.manipulations - done);
    const std::vector<int> hands = data::DrawHandCounts(n, &rng);
    sim::State state = sim::StateFromMesh(model, FlatCloth());
    for (int i = 0; i < n; ++i, ++done) {
      manip::Manipulation m;
      manip::Trajectory t;
      bool planned = false;
      for (int attempt = 0; attempt < kMaxDraws && !planned; ++attempt) {
        std::array<int, 2> vertices;
        if (!data::DrawManipulation(state.Positions(), hands[i], draw, &rng, &m, &vertices)) {
          ++c.unplannable;
          continue;
        }
        try {
          t = manip::PlanTrajectory(m, state.Positions(), arc);
          planned = true;
        } catch (const InputError&) {
          ++c.unplannable;
        }
      }
      if (!planned) break;  // this cloth has no corners left to take: start a fresh one
      ++c.manipulations;
      const Outcome o = RunOne(model, scenario, m, t, options, &state, &c);
      if (progress) progress(done + 1, options.manipulations);
      if (o == Outcome::kExplosion) ++c.explosions;
      if (o == Outcome::kNan) {
        ++c.nan;
        ++done;
        break;  // the state is unusable: the block's other manipulations start a fresh cloth
      }
    }
  }
  report.wall_s = start.Seconds();
  report.cpu_s = ThreadCpuSeconds() - cpu_start;
  return report;
}

}  // namespace refold::eval
