// The `refold` program: one subcommand per job. Exit codes: 0 success, 2 bad input (one line on
// stderr naming the problem), 1 any other failure.

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>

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

}  // namespace refold::cli

int main(int argc, char** argv) {
  using namespace refold;
  CLI::App app{
      "refold: online shape estimation, shape prediction and trajectory correction for cloth "
      "folding.\nRun `refold COMMAND --help` for the options of a command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("refold ") + REFOLD_VERSION);
  for (auto& [order, fn] : cli::Registry()) fn(app);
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
    std::cerr << "refold " << command << ": error: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "refold " << command << ": error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "refold " << command << ": failed: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
