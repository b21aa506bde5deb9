#pragma once
// `refold bench perception`: the perception path timed per 640x576 frame (segmentation cold and
// tracked, back-projection, voxelization) on a flat cloth and a lifted corner, and the VtM's
// training-input synthesis (docs/perception.md).

#include <nlohmann/json.hpp>

#include "core/grid.h"

namespace refold::perception {

/// The flat cloth with the corner at (-1, 1) and its triangle beyond -u + v = 0.8 lifted by 55
/// degrees about the diagonal: the benchmarks' occluding case.
Points LiftedCornerCloth();

/// Means over `reps` repetitions (>= 1; std::invalid_argument otherwise), wall and process CPU
/// milliseconds, with GrabCut at `grabcut_scale`: {"camera", "grabcut_scale", "reps",
/// "frames": {"flat" | "lifted-corner": {segment_cold_ms, segment_tracked_ms, backproject_ms,
/// voxelize_ms, frame_ms, segment_cold_cpu_ms, frame_cpu_ms, mask_iou_cold, mask_iou_tracked,
/// points, voxels}}, "training_input": {samples, cpu_ms_per_sample, ms_per_sample,
/// samples_per_minute, mean_occupied}}.
nlohmann::json BenchPerception(int reps, double grabcut_scale);

}  // namespace refold::perception
