#pragma once
// The paper's Fig. 9 protocol in simulation (`refold eval fabrics`, docs/materials.md): goal
// shapes folded on one fabric (the towel), each attempted on every fabric preset by the robot's
// pipeline, with and without correction, scored by the XY-projection IoU (the paper's score:
// 0.904 over its 18 real cases) and the outcome error. The robot's own simulator models the
// goals' fabric unless told the world's: a robot that does not know which cloth it holds.

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "correct/scenario.h"
#include "eval/fold.h"
#include "manip/manipulation.h"

namespace refold::eval {

/// One goal: a named manipulation of the flat cloth, whose outcome on the goal fabric is the goal.
struct FabricGoal {
  std::string name;
  manip::Manipulation manipulation;
};

/// Six folds of the flat cloth (the paper's Fig. 9 has six goals; its manipulations are not
/// given): half, quarter, diagonal, corner to centre, top edge, one corner across.
std::vector<FabricGoal> DefaultFabricGoals();

struct FabricsEvalOptions {
  /// The pipeline, controller and scenario; its material and robot_material are set per run.
  FoldOptions fold;
  std::vector<FabricGoal> goals = DefaultFabricGoals();
  std::string goal_fabric = "default";  ///< the fabric the goals are folded on
  /// The fabrics each goal is attempted on (sim Material::Named).
  std::vector<std::string> fabrics = {"default", "tshirt", "sweater", "swimsuit"};
  /// The robot's simulator models the world's fabric (else the goal fabric's).
  bool robot_knows_fabric = false;
  /// Start perturbation, one draw per goal (stream = the goal's index), the same on every fabric.
  correct::Perturbation perturbation;
  uint64_t seed = 1;  ///< seed of the start perturbations
  int jobs = 1;       ///< runs at once, one thread each (the report does not depend on it)
  bool progress = true;  ///< one line per run on stderr
  /// Throws InputError naming the problem: no goals or fabrics, an unknown fabric, a repeated
  /// name, jobs outside [1, 256]; the fold options' own checks.
  void Validate() const;
};

/// The experiment's result: the report and the meshes its picture is drawn from.
struct FabricsResult {
  /// Per fabric (`fabrics.<name>`): the mean IoU and outcome error with and without correction
  /// and the mean `goal_difference` (the fabric's own undisturbed fold from the unperturbed
  /// start against the goal: how much the fabrics differ, apart from the robot); `iou_mean` and
  /// `error_mean` over every run; `runs[]` (fabric, goal, both runs' error, IoU and
  /// corrections); the goals and the settings.
  nlohmann::json report;
  std::vector<Points> goals;     ///< per goal, world frame
  std::vector<Points> outcomes;  ///< the run with correction's outcome, per runs[] entry
};

/// Runs the experiment.
FabricsResult RunFabricsEval(const Models& models, const FabricsEvalOptions& options);

/// Writes PREFIX.json, PREFIX.md (the tables, the paper's score, `command`) and PREFIX.png (the
/// goal and the corrected outcome overlaid from above in the goal frame, a row per fabric, a
/// column per goal).
void WriteFabricsReport(const FabricsResult& result, const std::string& prefix,
                        const std::string& command);

}  // namespace refold::eval
