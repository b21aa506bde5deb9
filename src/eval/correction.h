#pragma once
// Table IV (paper §VII-F): trajectory correction in simulation. For the first-in-sequence test
// manipulations of a dataset, each scenario (none, slip, push) is run with and without
// correction from the recorded initial state with a seeded rigid perturbation
// (correct/scenario.h Perturbation), towards the recorded outcome as the goal, with the
// simulator's own mesh as the estimate (the paper's isolated experiment).

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "correct/scenario.h"
#include "eval/fold.h"

namespace refold::eval {

struct CorrectionEvalOptions {
  int count = 50;                     ///< test manipulations per scenario (paper: 50)
  /// When not empty: only these test sequences (ids), in this order, instead of the first
  /// `count`; each keeps its own start perturbation, so a run of the table can be redone alone.
  std::vector<int> sequences;
  uint64_t seed = 1;                  ///< seed of the start perturbations
  std::vector<correct::Scenario> scenarios = correct::AllScenarios();
  correct::Perturbation perturbation;
  /// which runs per manipulation: [0] without correction, [1] with (`--correct off|on|both`)
  std::array<bool, 2> runs = {true, true};
  FoldOptions fold;                   ///< controller / optimizer / scenario settings (not the scenario)
  bool progress = true;               ///< one line per run on stderr
  /// Runs at once, one thread each (the report is the same for any number).
  int jobs = 1;
  /// When set, each run's check log (refold fold's log.json) is written to
  /// LOGS_DIR/<scenario>-<sequence>-<with|without>.json, to see why a run went as it did.
  std::string logs_dir;
  void Validate() const;
};

/// Runs the experiment; the JSON holds table4.<scenario>.{with_correction,without_correction}
/// (mean outcome error, cloth lengths), iou.<scenario>.{...} (mean XY-projection IoU), both in
/// the fold options' goal frame, by_goal_frame.<world|cloth>.<scenario> (the same runs scored in
/// each frame), correction_time_s.{median,max,count} over every correction of the
/// with-correction runs, the settings and every run.
nlohmann::json RunCorrectionEval(const Models& models, const std::string& dataset_dir,
                                 const CorrectionEvalOptions& options);

/// Writes PREFIX.json and PREFIX.md (the table, the targets, the settings, `command`).
void WriteCorrectionReport(const nlohmann::json& report, const std::string& prefix,
                           const std::string& command);

}  // namespace refold::eval
