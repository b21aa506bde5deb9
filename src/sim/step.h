#pragma once
// Advancing the simulation: one 0.04 s frame of XPBD substeps (docs/simulator.md).

#include <Eigen/Dense>
#include <array>
#include <string>

#include "sim/model.h"
#include "sim/state.h"

namespace refold::sim {

/// Advances `state` by one frame (model.options.frame_time). `hand_motion[h]` is the
/// displacement of gripper h over the frame (m, world), spread evenly over the substeps and
/// ignored for a hand that holds nothing; `table_motion` is the table's XY displacement over the
/// frame (m), also spread evenly. Self-contained: any sequence of calls, with Grasp/Release in
/// between, is valid. Throws ComputeError (leaving `state` unusable) when the step diverges:
/// a NaN, or a vertex faster than model.options.max_speed.
void StepFrame(const Model& model, State* state, const std::array<Eigen::Vector3d, 2>& hand_motion,
               const Eigen::Vector2d& table_motion = Eigen::Vector2d::Zero());

/// Plastic flow of the isometric bending (Material::bending_yield_curvature): the interior
/// stencils bent beyond the yield move their rest values (State::bend_rest) to within it. Run
/// at the end of every frame; a no-op with the bending springs or an elastic material.
void PlasticFlow(const Model& model, State* state);

/// Strain between the grippers: their distance over the rest (geodesic) distance of the held
/// vertices, minus one. 0 unless both hands hold a vertex; positive when the cloth between them
/// is pulled longer than its rest length.
double GripperStrain(const Model& model, const State& state);

/// The largest strain |pa - pb| / rest - 1 over the stretch constraints (orthogonal neighbours).
double MaxStretchStrain(const Model& model, const State& state);

/// Empty when the state is sound; otherwise why not (a NaN position or velocity, or a vertex
/// faster than model.options.max_speed).
std::string DivergenceReason(const Model& model, const State& state);

/// Throws ComputeError with DivergenceReason() when the state has diverged.
void CheckDivergence(const Model& model, const State& state);

}  // namespace refold::sim
