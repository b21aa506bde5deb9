#pragma once
// Grasp candidates for dataset generation (paper §VII-B): the convex corners of the cloth's
// XY silhouette, found by corner detection on the rasterized silhouette, each mapped to the
// topmost vertex there (the one a gripper coming from above reaches first).

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <vector>

#include "core/grid.h"

namespace refold::data {

struct CornerOptions {
  double pixel = 0.002;          ///< silhouette raster resolution, m per pixel
  int max_corners = 24;          ///< Shi-Tomasi: at most this many candidates
  double quality = 0.05;         ///< Shi-Tomasi quality level (fraction of the best response)
  double min_distance = 0.016;   ///< m between two candidates
  int block_size = 5;            ///< Shi-Tomasi neighbourhood, pixels
  /// Convexity test: the fraction of silhouette pixels in a disk of this radius (m) around the
  /// boundary point must be below `max_fill`. A straight edge fills 1/2, a right-angled convex
  /// corner 1/4, a concave one more than 1/2 (about 0.04 more each, as boundary pixels lie half a
  /// pixel inside); 0.42 accepts corners sharper than about 140 deg.
  double convex_radius = 0.016;
  /// The corner is the boundary pixel with the smallest fill within this many pixels of the
  /// boundary pixel nearest to the detector's maximum.
  double snap_pixels = 4.0;
  double max_fill = 0.42;
  /// The grasped vertex is the topmost within this XY distance (m) of the corner (ties within
  /// 1 mm: the nearest in XY); the nearest vertex in XY when none is that close.
  double vertex_radius = 0.010;
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// A rasterized XY silhouette: 255 inside, 0 outside. Pixel (row r, col c) has its centre at
/// world (origin.x + (c + 0.5) * pixel, origin.y + (r + 0.5) * pixel).
struct Silhouette {
  cv::Mat image;                          ///< CV_8UC1
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double pixel = 0.002;
  Eigen::Vector2d PixelCentre(int row, int col) const {
    return {origin.x() + (col + 0.5) * pixel, origin.y() + (row + 0.5) * pixel};
  }
  /// Fraction of silhouette pixels in the disk of `radius` m around world point `xy`.
  double FillFraction(const Eigen::Vector2d& xy, double radius) const;
  /// Distance (m) from `xy` to the nearest boundary pixel centre of the silhouette.
  double BoundaryDistance(const Eigen::Vector2d& xy) const;
};

/// Fills every grid triangle's XY projection (a margin of 8 pixels around the shape).
Silhouette RasterizeSilhouette(const Points& mesh, double pixel);

struct Corner {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  ///< boundary point of the corner, world m
  double fill = 0;                                ///< fill fraction of the convexity test
  int vertex = -1;                                ///< vertex a gripper would take there
};

/// The convex corners of the mesh's XY silhouette, in a deterministic order (by detector
/// response, then position), distinct vertices. The flat cloth gives its 4 corner vertices.
std::vector<Corner> ConvexCorners(const Points& mesh, const CornerOptions& options = {});

/// The vertex a gripper reaching down at `xy` takes (CornerOptions::vertex_radius rule).
int TopmostVertexNear(const Points& mesh, const Eigen::Vector2d& xy, double radius);

}  // namespace refold::data
