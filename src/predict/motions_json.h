#pragma once
// The per-frame hand motions as JSON files (docs/data-format.md, "Motions JSON"): what `refold
// manip --json` prints, what `refold predict` and `refold correct` read and what `refold correct`
// writes. World frame, meters per frame, one row [dx0 dy0 dz0 dx1 dy1 dz1] per frame, settle
// frames included as zero rows.

#include <nlohmann/json.hpp>
#include <string>

#include "predict/predictor.h"

namespace refold::predict {

struct MotionsFile {
  HandMotions motions;
  /// The file's "settle_frames" (the zero rows at its end); -1 when it does not say.
  int settle_frames = -1;
};

/// Reads {"motions": [[dx0, dy0, dz0, dx1, dy1, dz1], ...], "settle_frames": N (optional)}, a
/// bare array of such rows, or rows of [[x, y, z], [x, y, z]]. Throws InputError naming the file
/// and the frame: not JSON, no rows, a row of the wrong width, a non-finite value (JSON null
/// reads as NaN), a settle_frames that is negative or more than the rows.
MotionsFile ReadMotionsJson(const std::string& path);

/// {"motion_frames": rows - settle, "settle_frames": settle, "motions": [...]}, the layout
/// ReadMotionsJson reads back. Throws std::invalid_argument when settle is outside [0, rows].
nlohmann::json MotionsJson(const HandMotions& motions, int settle_frames);

}  // namespace refold::predict
