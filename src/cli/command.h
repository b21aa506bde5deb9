#pragma once
// How subcommands join the `refold` program: each src/cli/*_cmd.cc file defines a static
// CommandRegistrar whose function adds its subcommand(s) to the app. Files are compiled into the
// executable directly (not a library) so the registrars always run.

#include <CLI/CLI.hpp>
#include <array>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "sim/model.h"

namespace refold::cli {

using RegisterFn = std::function<void(CLI::App&)>;

struct CommandRegistrar {
  /// `order` sorts commands in `refold --help` (lower first).
  CommandRegistrar(int order, RegisterFn fn);
};

/// The subcommand `name` of `parent`, created with `description` if it does not exist yet
/// (for groups such as `bench`, `eval`, `train`, `dataset` that several files extend).
CLI::App* Group(CLI::App& parent, const std::string& name, const std::string& description);

/// Writes `j` (pretty, with trailing newline) to `path` atomically.
void WriteJsonFile(const std::string& path, const nlohmann::json& j);

/// Parses a whitespace-separated list of numbers; throws InputError naming `what` when a token is
/// not a number or when `count` >= 0 and the count differs.
std::vector<double> ParseNumbers(const std::string& text, int count, const std::string& what);

/// "U1 V1 U2 V2" (geodesic grasp points of hand 0 and hand 1; "nan nan" for hand 1: one hand)
/// as the grid vertex each hand holds (-1: none). Throws InputError naming `what` for a point
/// outside [-1, 1]^2 or a missing hand 0.
std::array<int, 2> ParseGrasp(const std::string& text, const std::string& what);

/// `--arc-height` (ArcOptions::height_scale) on `cmd`, stored in `*value`; values outside
/// (0, 1] are rejected naming the option.
void AddArcHeightOption(CLI::App* cmd, double* value);

/// The simulator's solver flags as typed: `--bending`, `--bend-iterations`, `--strain-limit`.
struct BendingFlags {
  std::string model = sim::BendingModelName(sim::SimOptions{}.bending);
  int iterations = sim::SimOptions{}.bend_iterations;
  double strain_limit = sim::SimOptions{}.strain_limit;
  /// Sets options->bending (InputError for an unknown name), bend_iterations, strain_limit.
  void ApplyTo(sim::SimOptions* options) const;
};

/// Adds `--bending`, `--bend-iterations` and `--strain-limit` to `cmd`, stored in `*flags`.
void AddBendingOptions(CLI::App* cmd, BendingFlags* flags);

}  // namespace refold::cli
