#include "correct/calibration.h"

#include <stdexcept>

#include "core/enum_names.h"

namespace refold::correct {

namespace {
constexpr EnumNames<Calibration, 4> kCalibrationNames = {
    {{Calibration::kOff, "off"}, {Calibration::kStart, "start"},
     {Calibration::kReference, "reference"},
     {Calibration::kSensedReference, "sensed-reference"}}};
}  // namespace

std::string ToString(Calibration c) { return EnumName(kCalibrationNames, c); }

Calibration ParseCalibration(const std::string& name) {
  return ParseEnum(kCalibrationNames, name, "calibration");
}

bool UsesReference(Calibration c) {
  return c == Calibration::kReference || c == Calibration::kSensedReference;
}

namespace {

// The reference of an open-loop run of the plan, with the states it keeps.
Reference ReferenceOf(FoldResult run, std::map<int, Points> states) {
  Reference r;
  r.states = std::move(states);
  r.grasped = run.grasp_vertex;
  r.total_frames = run.total_frames;
  r.outcome = std::move(run.outcome);
  r.motions = std::move(run.executed);
  return r;
}

}  // namespace

Reference SimulateReference(const sim::Model& model, const Points& start,
                            const manip::Manipulation& m, const ControllerOptions& controller) {
  ControllerOptions plain = controller;
  plain.keep_every = 1;  // every frame: a realtime run checks wherever its last check ended
  plain.audit = false;
  FoldResult run = RunFold(model, start, m, start, {}, plain, nullptr, nullptr, nullptr);
  std::map<int, Points> states;
  for (auto& [frame, mesh] : run.snapshots) states[frame] = std::move(mesh);
  return ReferenceOf(std::move(run), std::move(states));
}

namespace {

// A planner that only keeps what the estimator gave at each check (SenseReference); its
// predictions are the estimate itself, and the run never corrects.
class EstimateRecorder : public Planner {
 public:
  void Observe(const ShapeEstimate& now, const HandMotions& executed) override {
    seen[static_cast<int>(executed.size())] = now.mesh;
  }
  Points PredictOutcome(const ShapeEstimate& now, const HandMotions&) override {
    return now.mesh;
  }
  CorrectionSummary Correct(const ShapeEstimate&, const Points&, int, HandMotions*) override {
    throw std::logic_error("SenseReference: the reference run corrected");
  }
  std::map<int, Points> seen;  ///< frame -> estimate (world)
};

}  // namespace

Reference SenseReference(const sim::Model& model, const Points& start, const manip::Manipulation& m,
                         const ControllerOptions& controller, Sensor* sensor,
                         Estimator* estimator) {
  if (sensor == nullptr || estimator == nullptr) {
    throw std::invalid_argument("SenseReference: needs a sensor and an estimator");
  }
  ControllerOptions plain = controller;
  plain.correct = false;
  plain.realtime = false;  // a check at every check_interval, as the world run's lookups expect
  plain.audit = false;
  EstimateRecorder recorder;
  FoldResult run = RunFold(model, start, m, start, {}, plain, sensor, estimator, &recorder);
  return ReferenceOf(std::move(run), std::move(recorder.seen));
}

CalibratedPlanner::CalibratedPlanner(Planner* inner, Calibration calibration)
    : inner_(inner), calibration_(calibration) {
  if (inner_ == nullptr) throw std::invalid_argument("CalibratedPlanner: no planner");
}

void CalibratedPlanner::SetReference(Reference reference) {
  if (reference.motions.size() != reference.total_frames) {
    throw std::invalid_argument("CalibratedPlanner::SetReference: motions do not cover the plan");
  }
  CheckGridMesh(reference.outcome, "reference outcome");
  reference_ = std::move(reference);
  have_reference_ = true;
}

void CalibratedPlanner::Begin(const Points& first_frame_mesh, const Points& goal) {
  inner_->Begin(first_frame_mesh, goal);
  goal_ = goal;
  offsets_.clear();
}

const Points* CalibratedPlanner::Offset(const ShapeEstimate& now, const HandMotions& motions,
                                        const Points* prediction) {
  if (calibration_ == Calibration::kOff) return nullptr;
  if (goal_.rows() != kVertices) throw std::logic_error("CalibratedPlanner: Begin was not called");
  if (calibration_ == Calibration::kStart) {  // one offset, from the first prediction
    if (offsets_.empty()) {
      offsets_[0] = (prediction ? *prediction : inner_->PredictOutcome(now, motions)) - goal_;
    }
    return &offsets_.begin()->second;
  }
  const size_t remaining = motions.size();
  auto it = offsets_.find(remaining);
  if (it != offsets_.end()) return &it->second;
  if (!have_reference_) throw std::logic_error("CalibratedPlanner: kReference without SetReference");
  if (remaining > reference_.total_frames) {
    throw std::logic_error("CalibratedPlanner: more motions left than the reference plan has");
  }
  const size_t k = reference_.total_frames - remaining;
  auto state = reference_.states.find(static_cast<int>(k));
  if (state == reference_.states.end()) {
    throw std::logic_error("CalibratedPlanner: the reference has no state at frame " +
                           std::to_string(k));
  }
  ShapeEstimate ref;
  ref.mesh = state->second;
  ref.grasped = reference_.grasped;
  const HandMotions planned(reference_.motions.begin() + k, reference_.motions.end());
  return &(offsets_[remaining] = inner_->PredictOutcome(ref, planned) - reference_.outcome);
}

Points CalibratedPlanner::PredictOutcome(const ShapeEstimate& now, const HandMotions& motions) {
  Points pred = inner_->PredictOutcome(now, motions);
  const Points* offset = Offset(now, motions, &pred);
  return offset ? Points(pred - *offset) : pred;
}

CorrectionSummary CalibratedPlanner::Correct(const ShapeEstimate& now, const Points& goal,
                                             int free_frames, HandMotions* motions) {
  // aim where the inner planner believes the planned trajectory lands
  const Points* offset = Offset(now, *motions, nullptr);
  return inner_->Correct(now, offset ? Points(goal + *offset) : goal, free_frames, motions);
}

void CalibratedPlanner::Prepare(const ShapeEstimate& now, const Points& goal, int free_frames,
                                const HandMotions& motions) {
  const Points* offset = Offset(now, motions, nullptr);  // as Correct aims
  inner_->Prepare(now, offset ? Points(goal + *offset) : goal, free_frames, motions);
}

}  // namespace refold::correct
