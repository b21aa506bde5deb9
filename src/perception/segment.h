#pragma once
// Cloth segmentation of a registered RGBD frame and back-projection of the masked depth into the
// world frame (paper §VII-G: GrabCut + contour detection). docs/perception.md describes the
// pipeline, its initialization, and what running GrabCut on a reduced region costs in mask IoU.

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/grid.h"
#include "perception/camera.h"
#include "perception/scene.h"

namespace refold::perception {

struct SegmentOptions {
  /// GrabCut runs on the region of interest resized by this factor (1 = full resolution); the
  /// boundary is then refined at full resolution (refine_band_px).
  double grabcut_scale = 0.25;
  /// GrabCut iterations when a previous mask initializes it (tracking).
  int track_iterations = 1;
  /// GrabCut iterations on a first frame (colour + depth prior initialization).
  int cold_iterations = 2;
  /// First frame: the region of interest is the image box of the world square
  /// |x - cx|, |y - cy| <= workspace_half on the table (meters).
  double workspace_half = 0.28;
  Eigen::Vector2d workspace_centre = Eigen::Vector2d::Zero();
  /// First frame: when the cloth is not found in the workspace square or reaches its edge (a
  /// fold that left it off the table's centre), the search is repeated over this larger square,
  /// the table top the default camera sees (x from -0.40 to 0.50 m, |y| <= 0.45 m). 0: no
  /// second search. The small square stays first: its border samples the table alone.
  double table_half = 0.45;
  Eigen::Vector2d table_centre = Eigen::Vector2d(0.05, 0.0);
  /// Tracking: the region of interest is the previous mask's box grown by this many pixels.
  int roi_margin_px = 24;
  /// Anything higher above the table is not cloth (arms, the robot), meters.
  double max_cloth_height = 0.20;
  /// Depth prior: pixels higher than this above the table are probably cloth, meters.
  double lifted_height = 0.012;
  /// Colour prior on a first frame: Mahalanobis distance (squared) from the table colour, sampled
  /// on the border of the region of interest, above which a pixel is probably cloth.
  double table_color_distance2 = 16.0;
  /// Points inside the given grippers' solids grown by this margin are excluded, meters.
  double hand_margin = 0.01;
  ArmGeometry arm;  ///< gripper and forearm solids for the exclusion
  /// After GrabCut on a reduced image, pixels within this many full-resolution pixels of the
  /// upsampled boundary are relabelled by a per-pixel colour test (one Gaussian for the cloth and
  /// one for the background, learnt from the pixels just inside and outside the band).
  /// 0 disables; ignored at grabcut_scale 1.
  int refine_band_px = 3;
  /// Contour filtering: outer contours smaller than this fraction of the largest are dropped...
  double min_component_fraction = 0.05;
  /// ...and holes smaller than this many pixels (full resolution) are filled.
  int min_hole_px = 40;
  void Validate() const;
};

/// What SegmentCloth did, for reports and benchmarks.
struct SegmentInfo {
  cv::Rect roi;            ///< region of interest, full-resolution pixels
  bool tracked = false;    ///< initialized from a previous mask
  int iterations = 0;      ///< GrabCut iterations run
  int components = 0;      ///< contours kept
  int excluded_px = 0;     ///< pixels removed as arms/grippers (height or given positions)
  int refined_px = 0;      ///< boundary pixels whose label the colour refinement changed
  bool widened = false;    ///< a first frame searched the table square (SegmentOptions::table_half)
  bool retracked = false;  ///< the previous mask found nothing, so the frame was searched afresh
};

/// Checks a colour/depth pair against each other and the camera; throws InputError naming the
/// files: color must be 8-bit 3-channel, depth 16-bit single-channel, same size as each other
/// and as the camera's image.
void CheckRgbd(const cv::Mat& color, const cv::Mat& depth, const Camera& camera,
               const std::string& color_name = "color image",
               const std::string& depth_name = "depth image");

/// Height above the table (world z, meters) of each pixel; NaN where depth is missing.
cv::Mat HeightMap(const cv::Mat& depth, const Camera& camera, const cv::Rect& roi);

/// The cloth mask (CV_8UC1, 255 = cloth, full image size). `previous_mask` (same size, may be
/// empty) initializes GrabCut from the last frame; `grippers` (world, may be empty or NaN) are
/// excluded with their forearms. When the cloth is not found from `previous_mask`, the frame is
/// searched as a first frame (SegmentInfo::retracked). Returns an all-zero mask when no cloth
/// is found.
cv::Mat SegmentCloth(const cv::Mat& color, const cv::Mat& depth, const Camera& camera,
                     const SegmentOptions& options = {}, const cv::Mat& previous_mask = cv::Mat(),
                     const std::vector<Eigen::Vector3d>& grippers = {},
                     SegmentInfo* info = nullptr);

struct BackProjectOptions {
  double max_cloth_height = 0.20;  ///< points higher above the table are dropped, meters
  double min_height = -0.01;       ///< points lower (below the table) are dropped, meters
  /// Pixels whose depth differs from a 4-neighbour's by more than this are dropped (mixed
  /// pixels at depth edges), meters. <= 0 disables.
  double edge_jump = 0.01;
  /// The mask is eroded by this many pixels first: boundary pixels mix cloth and table on a
  /// real sensor, and a mask boundary off by a pixel puts table points 2-3 mm off the cloth.
  int erode_px = 1;
  double hand_margin = 0.01;       ///< points inside given grippers' solids + margin dropped
  ArmGeometry arm;
  void Validate() const;
};

/// World points (meters) of the masked pixels with valid depth.
Points BackProjectMask(const cv::Mat& depth, const cv::Mat& mask, const Camera& camera,
                       const BackProjectOptions& options = {},
                       const std::vector<Eigen::Vector3d>& grippers = {});

/// Intersection over union of two binary masks (non-zero = in); 1 when both are empty.
double MaskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace refold::perception
