#include "correct/calibration.h"

#include <stdexcept>

#include "core/enum_names.h"

namespace refold::correct {

std::string ToString(Calibration c) {
  static constexpr EnumNames<Calibration, 3> kNames = {
      {{Calibration::kOff, "off"}, {Calibration::kStart, "start"},
       {Calibration::kReference, "reference"}}};
  return EnumName(kNames, c);
}

Reference SimulateReference(const Model& model, const Points& start, const Manipulation& m,
                            const ControllerOptions& controller) {
  ControllerOptions plain = controller;
  plain.keep_every = controller.check_interval;
  plain.audit = false;
  FoldResult run = RunFold(model, start, m, start, {}, plain, nullptr, nullptr, nullptr);
  Reference r;
  for (auto& [frame, mesh] : run.snapshots) r.states[frame] = std::move(mesh);
  r.grasped = run.grasp_vertex;
  r.total_frames = run.total_frames;
  r.outcome = run.outcome;
  r.motions = run.executed;
  return r;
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
