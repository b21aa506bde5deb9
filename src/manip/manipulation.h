#pragma once
// The paper's 6-value manipulation format (§VII-A) and the arc trajectories it defines.
// Grasp points are geodesic (u, v) in [-1, 1]^2; the displacement d is in normalized units
// (docs/conventions.md). Hand 0 takes g1; hand 1 takes g2 (absent: NaN NaN, single-handed).

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

#include "core/grid.h"

namespace refold::manip {

/// The longest displacement a manipulation may have, normalized units (about 1.4 m, beyond the
/// reach of a table-top arm): longer ones are refused, since their motions grow without bound.
inline constexpr double kMaxDisplacement = 8.0;
/// The most frames of hand motion a prediction takes (10,000 frames are 400 s, 60 times the
/// longest random manipulation), and the most settle frames appended after them: the bounds
/// that keep a prediction's allocation finite.
inline constexpr int kMaxMotionFrames = 10000;
inline constexpr int kMaxSettleFrames = 1000;

struct Manipulation {
  Eigen::Vector2d g1 = Eigen::Vector2d::Zero();  ///< geodesic grasp point of hand 0
  Eigen::Vector2d g2 = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector2d d = Eigen::Vector2d::Zero();   ///< displacement, normalized units

  bool dual() const { return !std::isnan(g2.x()); }
  int hands() const { return dual() ? 2 : 1; }

  /// Parses "U1 V1 U2 V2 DX DY" (U2 V2 may be "nan nan"). Throws InputError naming the problem:
  /// wrong count, a non-number, a grasp outside [-1, 1], a NaN displacement or one
  /// longer than kMaxDisplacement.
  static Manipulation Parse(const std::string& text);
  /// From 6 values (the dataset's [K,6] rows); same checks as Parse.
  static Manipulation FromArray(const std::array<double, 6>& v);
  std::array<double, 6> ToArray() const;
  std::string ToString() const;

  /// The mirror-image fold: u -> -u and dx -> -dx, so on the flat cloth (u along x, centred on
  /// the origin) the hands' paths are those of this fold with x -> -x. A data augmentation:
  /// from a start mesh mirrored the same way, it folds to the mirrored outcome.
  Manipulation Mirrored() const;
  /// The fold turned by `quarter_turns` x 90 degrees about z (counter-clockwise): (u, v) and
  /// (dx, dy) both turned, so on the flat cloth the hands' paths are this fold's turned about
  /// the origin. Any integer (negative: clockwise).
  Manipulation Rotated(int quarter_turns) const;
};

/// How arcs become per-frame motions.
struct ArcOptions {
  /// Gripper speed along the longer arc, m/s. Chosen so random manipulations average about 165
  /// motion frames like the paper's data (docs/conventions.md): on the paper's circle,
  /// `refold generate` measured a mean of 311 motion frames at 0.035 m/s, so 0.066 m/s; the
  /// default flatter arc is 9 % shorter on average (3000 random first manipulations), so 0.060.
  double speed = 0.060;
  /// Height of the arcs above the straight grasp-release line, as a fraction of the paper's
  /// circle (1: the paper's arc). 0.8 by default: the paper's circle is longer than the flap it
  /// carries in a half fold and drags the crease 3 cm (docs/conventions.md, docs/simulator.md).
  double height_scale = 0.8;
  double frame_time = kFrameTime;  ///< seconds per frame
  int settle_frames = kSettleFrames;  ///< zero-motion frames after release
  int min_frames = 1;              ///< at least this many motion frames
  void Validate() const;
};

/// The Cartesian arc of one hand: the shortest segment of the vertical circle centred at height
/// grasp.z through the grasp and release points (§VII-A), squashed vertically towards the
/// straight grasp-release line by `height_scale` (1: the circle itself).
struct Arc {
  Eigen::Vector3d grasp = Eigen::Vector3d::Zero();    ///< world, meters
  Eigen::Vector3d release = Eigen::Vector3d::Zero();  ///< world, meters
  double height_scale = 1.0;  ///< ArcOptions::height_scale
  double Length() const;
  /// The point at fraction t in [0, 1] of the arc length.
  Eigen::Vector3d At(double t) const;
  /// The segments + 1 points that divide the arc evenly by length (At(f / segments)).
  std::vector<Eigen::Vector3d> Divide(int segments) const;
};

/// A manipulation turned into hand positions and per-frame motions on a given cloth state.
struct Trajectory {
  int hands = 1;              ///< 1 or 2
  std::array<int, 2> grasp_vertex = {-1, -1};  ///< vertex index held by each hand (-1: none)
  std::array<Arc, 2> arcs;    ///< arcs[h] valid for h < hands
  int motion_frames = 0;      ///< frames with motion; release happens at frame motion_frames
  int settle_frames = 0;
  /// positions[f][h], f in [0, motion_frames]: hand h at frame f (positions[0] = grasp point).
  std::vector<std::array<Eigen::Vector3d, 2>> positions;
  /// motions[f][h] = positions[f+1][h] - positions[f][h] for f < motion_frames, zero after
  /// (settle) and for a hand that holds nothing. Size motion_frames + settle_frames.
  std::vector<std::array<Eigen::Vector3d, 2>> motions;

  int TotalFrames() const { return motion_frames + settle_frames; }
};

/// Release points of a manipulation (world, meters) from the Cartesian grasp points.
/// Two hands: mirror over the line m through p = (g1 + g2 + d) / 2 perpendicular to d.
/// One hand: g1 + d. Heights: g.z + min(0.2 normalized, k / 2), k the XY grasp-release distance.
std::array<Eigen::Vector3d, 2> ReleasePoints(const Manipulation& m,
                                             const std::array<Eigen::Vector3d, 2>& grasp_world);

/// Plans the manipulation on `mesh` (world frame): grasps the vertices nearest to g1 (and g2),
/// builds both arcs and divides them into one shared number of frames at `options.speed`.
Trajectory PlanTrajectory(const Manipulation& m, const Points& mesh, const ArcOptions& options = {});

}  // namespace refold::manip
