// The `refold` program: one subcommand per job. Exit codes: 0 success; 2 bad input or an unusable
// environment (a missing, corrupt or absurd file or value, a full disk, an unwritable path): one
// line on stderr naming it; 1 an internal fault (a bug): one line with the word "internal".

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <new>
#include <regex>
#include <sstream>

#include <c10/util/Exception.h>
#include <opencv2/core.hpp>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/grid.h"

namespace refold::cli {
namespace {

std::multimap<int, RegisterFn>& Registry() {
  static std::multimap<int, RegisterFn> r;
  return r;
}

}  // namespace

CommandRegistrar::CommandRegistrar(int order, RegisterFn fn) {
  Registry().emplace(order, std::move(fn));
}

CLI::App* Group(CLI::App& parent, const std::string& name, const std::string& description) {
  for (CLI::App* sub : parent.get_subcommands([](CLI::App*) { return true; })) {
    if (sub->get_name() == name) return sub;
  }
  CLI::App* g = parent.add_subcommand(name, description);
  g->require_subcommand(1);
  return g;
}

void WriteJsonFile(const std::string& path, const nlohmann::json& j) {
  AtomicWriteString(path, j.dump(2) + "\n");
}

std::vector<double> ParseNumbers(const std::string& text, int count, const std::string& what) {
  std::istringstream s(text);
  std::vector<double> v;
  std::string tok;
  while (s >> tok) {
    char* end = nullptr;
    double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') {
      throw InputError(what + ": '" + tok + "' is not a number");
    }
    v.push_back(x);
  }
  if (count >= 0 && static_cast<int>(v.size()) != count) {
    throw InputError(what + ": expected " + std::to_string(count) + " numbers, got " +
                     std::to_string(v.size()));
  }
  return v;
}

std::array<int, 2> ParseGrasp(const std::string& text, const std::string& what) {
  const std::vector<double> g = ParseNumbers(text, 4, what);
  std::array<int, 2> grasped = {-1, -1};
  for (int h = 0; h < 2; ++h) {
    const double u = g[2 * h], v = g[2 * h + 1];
    if (std::isnan(u) && std::isnan(v) && h == 1) continue;
    if (!std::isfinite(u) || !std::isfinite(v) || std::abs(u) > 1 || std::abs(v) > 1) {
      throw InputError(what + ": hand " + std::to_string(h) + " point (" + std::to_string(u) +
                       ", " + std::to_string(v) + ") is outside the cloth [-1, 1]^2");
    }
    grasped[h] = NearestVertex(u, v);
  }
  return grasped;
}

void AddArcHeightOption(CLI::App* cmd, double* value) {
  cmd->add_option("--arc-height", *value,
                  "arc height above the grasp-release line, as a fraction of the paper's circle "
                  "(1: the paper's arc; docs/conventions.md)")
      ->check([](const std::string& text) {
        char* end = nullptr;
        const double x = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return std::string("is not a number");
        return x > 0 && x <= 1 ? std::string() : std::string("must be in (0, 1]");
      });
}

void BendingFlags::ApplyTo(sim::SimOptions* options) const {
  options->bending = sim::ParseBendingModel(model);
  options->bend_iterations = iterations;
  options->strain_limit = strain_limit;
}

void AddBendingOptions(CLI::App* cmd, BendingFlags* flags) {
  cmd->add_option("--bending", flags->model, "bending model: springs or isometric (docs/simulator.md)")
      ->capture_default_str();
  cmd->add_option("--bend-iterations", flags->iterations,
                  "sweeps over the isometric bending constraints per substep")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--strain-limit", flags->strain_limit,
                  "strain limiting: after each substep's sweeps no stretch or shear edge stays "
                  "longer than (1 + S) times its rest length (0: off; docs/simulator.md)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
}

/// The first line of a library's message: LibTorch and OpenCV append traces and source lines.
std::string FirstLine(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.pop_back();
  return line;
}

/// Every floating-point option refuses NaN and infinities, and every unsigned one a minus sign
/// (CLI11 would wrap -1 to 2^64 - 1), whatever its own checks say; in every subcommand.
void RefuseNonFiniteNumbers(CLI::App* app) {
  for (CLI::Option* opt : app->get_options()) {
    const std::string type = opt->get_type_name();
    if (type == "FLOAT") {
      opt->check(CLI::Validator(
          [](std::string& text) {
            char* end = nullptr;
            const double x = std::strtod(text.c_str(), &end);
            return end != text.c_str() && !std::isfinite(x) ? std::string("must be a finite number")
                                                            : std::string();
          },
          "", "finite"));
    } else if (type == "UINT") {
      opt->check(CLI::Validator(
          [](std::string& text) {
            return text.find('-') != std::string::npos ? std::string("must be >= 0")
                                                       : std::string();
          },
          "", "unsigned"));
    }
  }
  for (CLI::App* sub : app->get_subcommands([](CLI::App*) { return true; })) {
    RefuseNonFiniteNumbers(sub);
  }
}

/// The deepest subcommand that was parsed (the one whose callback ran).
const CLI::App* RunningCommand(const CLI::App& app) {
  for (const CLI::App* sub : app.get_subcommands()) return RunningCommand(*sub);
  return &app;
}

/// The running command's flag for an options field ("max_displacement"): the flag of that name
/// (--max-displacement), else the longest flag its name begins with (batch_size: --batch), else
/// the shortest flag that ends with it (translation: --perturb-translation), else the flag of
/// its initials (learning_rate: --lr), else that of the name without a unit suffix
/// (rotation_deg: --perturb-rotation); empty when none.
std::string FlagForField(const CLI::App& command, std::string field) {
  std::replace(field.begin(), field.end(), '_', '-');
  std::string initials(1, field[0]), best, ending;
  for (size_t i = 1; i < field.size(); ++i) {
    if (field[i - 1] == '-') initials += field[i];
  }
  for (const CLI::Option* opt : command.get_options()) {
    for (const std::string& name : opt->get_lnames()) {
      if (name == field) return "--" + name;
      if (field.rfind(name + "-", 0) == 0 && name.size() > best.size()) best = name;
      const std::string tail = "-" + field;
      if (name.size() > tail.size() && name.compare(name.size() - tail.size(), tail.size(), tail) == 0 &&
          (ending.empty() || name.size() < ending.size())) {
        ending = name;
      }
    }
  }
  if (!best.empty()) return "--" + best;
  if (!ending.empty()) return "--" + ending;
  if (initials.size() >= 2 && command.get_option_no_throw("--" + initials)) return "--" + initials;
  // a field named with its unit (rotation_deg) whose flag is not (--perturb-rotation)
  for (const std::string unit : {"-deg", "-ms", "-s", "-m"}) {
    if (field.size() > unit.size() + 1 &&
        field.compare(field.size() - unit.size(), unit.size(), unit) == 0) {
      return FlagForField(command, field.substr(0, field.size() - unit.size()));
    }
  }
  return "";
}

/// An options or config struct's Validate() names its fields ("GenerateOptions.max_displacement");
/// the user reads the flag they typed instead, where the running command has one.
std::string WithFlagNames(std::string message, const CLI::App& app) {
  static const std::regex field(R"(\b[A-Z][A-Za-z]*(?:Options|Config|Perturbation)\.([a-z_]+)|\bPerturbation\.([a-z_]+))");
  const CLI::App* command = RunningCommand(app);
  std::smatch m;
  std::string out;
  while (std::regex_search(message, m, field)) {
    const std::string flag = FlagForField(*command, m[1].matched ? m[1].str() : m[2].str());
    out += m.prefix().str() + (flag.empty() ? m[0].str() : flag);
    message = m.suffix().str();
  }
  return out + message;
}

}  // namespace refold::cli

int main(int argc, char** argv) {
  using namespace refold;
  CLI::App app{
      "refold: online shape estimation, shape prediction and trajectory correction for cloth "
      "folding.\nRun `refold COMMAND --help` for the options of a command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("refold ") + REFOLD_VERSION);
  for (auto& [order, fn] : cli::Registry()) fn(app);
  cli::RefuseNonFiniteNumbers(&app);
  std::string command = argc > 1 ? argv[1] : "";
  if (!command.empty() && command[0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
      known |= sub->get_name() == command;
    }
    if (!known) {
      std::cerr << "refold: error: unknown command '" << command << "' (see refold --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "refold " << command << ": error: " << e.what() << "\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "refold " << command << ": error: "
              << cli::WithFlagNames(cli::FirstLine(e.what()), app) << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "refold " << command << ": error: "
              << cli::WithFlagNames(cli::FirstLine(e.what()), app) << "\n";
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // a path the user named cannot be created, renamed or read (exists, permissions, full disk)
    const std::string path = e.path1().empty() ? std::string("a path") : e.path1().string();
    std::cerr << "refold " << command << ": error: " << path << ": " << e.code().message()
              << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "refold " << command
              << ": error: out of memory (an input or option asks for more than this machine "
                 "has)\n";
    return 2;
  } catch (const c10::Error& e) {
    std::cerr << "refold " << command << ": internal error in LibTorch: "
              << cli::FirstLine(e.what_without_backtrace()) << "\n";
    return 1;
  } catch (const cv::Exception& e) {
    std::cerr << "refold " << command << ": internal error in OpenCV: " << cli::FirstLine(e.err)
              << " (" << e.func << ")\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "refold " << command << ": internal error: " << cli::FirstLine(e.what()) << "\n";
    return 1;
  }
  return 0;
}
