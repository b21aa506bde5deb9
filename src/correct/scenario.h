#pragma once
// The evaluation scenarios of paper §VII-C and the seeded start perturbation that keeps the
// undisturbed scenario honest (docs/correction.md).
//
//   none  the simulator as in the dataset
//   slip  cloth-table friction lowered from the material's 0.3 to `slip_friction` (0.175: the
//         value whose no-correction error, 0.061 cloth lengths, matches the paper's 0.059)
//   push  the table moves `push_distance` (0.03 m) along the manipulation's displacement
//         direction, evenly over the manipulation's frames [push_from, push_to) with
//         push_from = 10 and push_to = max(11, motion_frames / 2) (halfway through the motion)

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "core/grid.h"
#include "manip/manipulation.h"
#include "sim/model.h"

namespace refold::correct {

enum class Scenario { kNone, kSlip, kPush };

/// "none", "slip", "push"; InputError naming the known names otherwise.
Scenario ParseScenario(const std::string& name);
std::string ToString(Scenario s);
std::vector<Scenario> AllScenarios();

struct ScenarioOptions {
  /// Cloth-table (kinetic) friction of the slip scenario; the default material has 0.3. 0.175
  /// matches the paper's error without correction (docs/conventions.md).
  double slip_friction = 0.175;
  /// Total table travel of the push scenario, meters (the hardware test moved the cloth "a few
  /// centimeters").
  double push_distance = 0.03;
  /// First manipulation frame (0-based) of the push.
  int push_from = 10;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// Per-frame disturbance of one manipulation in one scenario.
struct Disturbance {
  Scenario scenario = Scenario::kNone;
  int push_from = 0, push_to = 0;                       ///< frames [from, to) move the table
  Eigen::Vector2d push_total = Eigen::Vector2d::Zero();  ///< world XY, meters
  /// Table motion over manipulation frame f (zero outside [push_from, push_to)).
  Eigen::Vector2d TableMotion(int f) const;
};

/// The disturbance of `scenario` for manipulation `m` with `motion_frames` motion frames.
/// The push direction is d / |d| (world XY; +x when d = 0).
Disturbance MakeDisturbance(Scenario scenario, const manip::Manipulation& m, int motion_frames,
                            const ScenarioOptions& options = {});

/// The simulator model of a scenario: `material` with the slip friction for kSlip.
sim::Model ScenarioModel(Scenario scenario, const sim::Material& material,
                         const ScenarioOptions& options = {}, const sim::SimOptions& sim = {});

/// The seeded start perturbation of an evaluation run: a rigid motion of the start mesh, a
/// rotation about z through its XY box centre by N(0, rotation_deg) degrees and an XY
/// translation of N(0, translation) meters per axis.
struct Perturbation {
  double translation = 0.003;  ///< meters (std per axis)
  /// degrees (std): 2.5 matches the paper's undisturbed error without correction, 0.026
  /// (docs/conventions.md, "Disturbance scenarios")
  double rotation_deg = 2.5;
  void Validate() const;
};

/// `mesh` perturbed per `p` with the stream `stream` of `seed`.
Points PerturbStart(const Points& mesh, const Perturbation& p, uint64_t seed, uint64_t stream);

}  // namespace refold::correct
