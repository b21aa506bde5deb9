#pragma once
// Removing a planner's own prediction error (our addition; kOff = the paper;
// docs/correction.md). CalibratedPlanner wraps any Planner (the learned predictor's NetPlanner
// or the simulator's SimPlanner):
//  - kStart: the first prediction of a manipulation (frame 0, the whole planned trajectory)
//    fixes offset = prediction - goal, the predictor's error on the plan. Later predictions
//    have it subtracted, and corrections aim at goal + offset. A predictor with a systematic
//    error then triggers on drift the world causes (slip, a push) rather than on its bias.
//  - kReference: the same at every check, against a reference rollout of the plan (the
//    robot's own simulation of it, made before it starts; SetReference): at frame k,
//    offset_k = prediction(reference state at k, planned motions from k) - reference outcome.
//    The predictor's error changes along a manipulation; this removes it at the frame where
//    it is made, so what is left is the predicted effect of the difference between the world
//    and the reference.
//  - kSensedReference: kReference on the reference as the robot's sensor and estimator see it
//    (SenseReference): offset_k = prediction(estimate of the reference at k, planned motions
//    from k) - reference outcome, the whole pipeline's error on the plan at that frame, the
//    estimator's included.
// With an exact predictor and a plan that reaches the goal both offsets are zero and this is
// the paper's rule.

#include <map>
#include <string>

#include "correct/controller.h"

namespace refold::correct {

enum class Calibration { kOff, kStart, kReference, kSensedReference };
/// kReference and kSensedReference: the offsets come from a Reference (SetReference).
bool UsesReference(Calibration c);
std::string ToString(Calibration c);
/// "off", "start", "reference" or "sensed-reference"; InputError naming the choices otherwise.
Calibration ParseCalibration(const std::string& name);

/// A rollout of the initial plan that the world is expected to follow (kReference).
struct Reference {
  std::map<int, Points> states;   ///< manipulation frame -> mesh (world), at least every check
  std::array<int, 2> grasped = {-1, -1};  ///< the vertex each hand holds while it moves
  size_t total_frames = 0;        ///< motion + settle frames of the plan
  Points outcome;                 ///< settled mesh after the plan (world)
  HandMotions motions;            ///< the planned per-frame world motions (size total_frames)
};

/// The reference of a plan: `RunFold` open loop on `model` (the robot's simulator: nominal
/// physics, no disturbance), keeping the state at every frame.
Reference SimulateReference(const sim::Model& model, const Points& start,
                            const manip::Manipulation& m, const ControllerOptions& controller);

/// The reference as the robot sees it (kSensedReference): the plan run open loop on `model` as
/// SimulateReference does, but only at every check (`controller.check_interval`; so not for a
/// realtime run, whose checks move with their cost), and there the state is what
/// `estimator` makes of `sensor`'s observation, not the simulator's mesh. Give them a noise seed
/// other than the world run's: the robot cannot know the noise of frames it has not taken.
Reference SenseReference(const sim::Model& model, const Points& start, const manip::Manipulation& m,
                         const ControllerOptions& controller, Sensor* sensor, Estimator* estimator);

class CalibratedPlanner : public Planner {
 public:
  /// `inner` (not owned) must outlive this. kOff passes everything through.
  CalibratedPlanner(Planner* inner, Calibration calibration);
  /// The reference of kReference, for the manipulations that follow (kept across Begin).
  void SetReference(Reference reference);
  void Begin(const Points& first_frame_mesh, const Points& goal) override;
  // every Planner call, Prepare included, reaches the inner planner
  void Observe(const ShapeEstimate& now, const HandMotions& executed) override {
    inner_->Observe(now, executed);
  }
  std::string Belief() const override { return inner_->Belief(); }
  void Declined() override { inner_->Declined(); }
  void Prepare(const ShapeEstimate& now, const Points& goal, int free_frames,
               const HandMotions& motions) override;
  Points PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) override;
  CorrectionSummary Correct(const ShapeEstimate& now, const Points& goal, int free_frames,
                            HandMotions* motions) override;

 private:
  /// The offset to remove from predictions from `now` with `motions` left (world; nullptr:
  /// none). `prediction`: the inner planner's prediction for them, if the caller has it.
  const Points* Offset(const ShapeEstimate& now, const HandMotions& motions,
                       const Points* prediction);

  Planner* inner_;
  Calibration calibration_;
  Points goal_;
  std::map<size_t, Points> offsets_;  ///< remaining frames -> offset (this manipulation)
  Reference reference_;
  bool have_reference_ = false;
};

}  // namespace refold::correct
