#pragma once
// Pictures of cloth states in the style of the paper's Fig. 6: a top-down view and a lateral
// view side by side, shaded, the cloth textured by its geodesic coordinates so the labeling is
// visible, grasp points marked. OpenCV images (CV_8UC3, BGR).

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/grid.h"

namespace refold::render {

struct RenderOptions {
  int panel_size = 320;          ///< pixels per panel side
  double extent = 0.36;          ///< meters shown across a panel (centred on the shape)
  bool fixed_centre = false;     ///< centre on `centre` instead of the shape's XY box centre
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::string title;             ///< drawn on top when not empty
  /// Points to mark (world, meters), e.g. grasp points or gripper positions.
  std::vector<Eigen::Vector3d> markers;
  void Validate() const;
};

/// Top-down (left) and lateral (right, seen from -y) panels of a 32x32 grid mesh.
cv::Mat RenderMeshPanels(const Points& mesh, const RenderOptions& options = {});

/// The same two panels for a point cloud (dots coloured by height).
cv::Mat RenderPointPanels(const Points& points, const RenderOptions& options = {});

/// Stacks images vertically (`vertical`) or horizontally, padding to a common size.
cv::Mat Tile(const std::vector<cv::Mat>& images, bool vertical = false);

/// Adds a caption band under an image.
cv::Mat Caption(const cv::Mat& image, const std::string& text);

/// Writes a PNG atomically; throws InputError when the path is not writable.
void WritePng(const std::string& path, const cv::Mat& image);

}  // namespace refold::render
