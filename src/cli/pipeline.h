#pragma once
// The options that choose the fold pipeline, declared once for `refold fold`, `refold eval
// correction`, `refold demo` and `refold correct`. `--pipeline best` (the default) is refold's
// best measured configuration, `--pipeline paper` the paper's; an explicit flag overrides the
// pipeline's choice of that option (docs/correction.md, "Pipelines").

#include <CLI/CLI.hpp>
#include <string>

#include "eval/fold.h"

namespace refold::cli {

/// What a pipeline chooses.
struct Pipeline {
  std::string estimate, planner, optimizer;
  bool identify_friction = false, one_step = false;  ///< applied with the sim planner only
  double threshold = 0;
  /// Of a whole fold only (kFold; a single check, kCheck, has neither):
  std::string calibration = "off";  ///< correct::Calibration's name
  double max_total_shift = 0;       ///< OptimizerOptions::max_total_release_shift
  double min_gain = -1;             ///< ControllerOptions::min_predicted_gain (< 0: no gate)
};

/// "best": rgbd-model, sim planner, friction identified, one step, trigger 0.001;
/// "paper": rgbd (VtM + refinement), learned predictor, Adam, trigger 0.003, and our two
/// additions that make its corrections beat none (docs/correction.md, "Pipelines"): the sensed
/// reference calibration and a whole-manipulation trust region of 0.05.
/// InputError for another name.
Pipeline PipelineNamed(const std::string& name);

/// The chosen pipeline and its choices after ResolvePipeline.
struct PipelineArgs {
  std::string pipeline = "best";
  Pipeline chosen;
  bool whole_fold = true;  ///< set by AddPipelineOptions: kFold (calibration, total shift)
};

/// kFold: fold, eval correction, demo (all options); kCheck: `refold correct`, one check on a
/// given shape (no --estimate, no --identify-friction).
enum class PipelineScope { kFold, kCheck };

/// Declares --pipeline, --estimate (kFold), --planner, --optimizer, --identify-friction (kFold),
/// --one-step, --threshold, --calibration (kFold), --max-total-shift (kFold) and --min-gain
/// (kFold) on `cmd`.
void AddPipelineOptions(CLI::App* cmd, PipelineArgs* a, PipelineScope scope);

/// After parsing: each choice not given on the command line takes the pipeline's value; with
/// a planner other than sim, identify-friction and one-step are off unless given.
void ResolvePipeline(const CLI::App& cmd, PipelineArgs* a);

/// Sets the estimate, planner, optimizer, friction identification, one-step, trigger,
/// calibration, whole-manipulation trust region and gate of `o`.
void ApplyPipeline(const Pipeline& p, eval::FoldOptions* o);

/// The command-line text that selects `a`: " --pipeline paper" for the paper's, then each
/// choice that differs from the pipeline's.
std::string PipelineCommandText(const PipelineArgs& a);

/// Whether `name` was given on `cmd`'s command line (false for an option `cmd` lacks).
bool Given(const CLI::App& cmd, const std::string& name);

}  // namespace refold::cli
