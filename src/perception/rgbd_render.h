#pragma once
// Synthetic RGBD frames of a scene (docs/perception.md): a textured table at z = 0 with a floor
// beyond it, the cloth mesh (a colour distinct from the table, shaded, faint weave texture), and
// the grippers and forearms as solids (scene.h). Depth is the camera z in depth_unit (mm),
// 0 = missing, with a seeded noise model: Gaussian noise whose std grows with range, pixels lost
// at grazing incidence and a small random dropout.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "core/grid.h"
#include "perception/camera.h"
#include "perception/scene.h"

namespace refold::perception {

enum class TableTexture { kWood, kChecker };

struct RgbdOptions {
  bool noise = true;            ///< false: exact depth (rounded to depth units), clean colour
  /// true (needs noise off): only the pixels the cloth or a hand covers, and their 4-neighbours
  /// (which the back-projection's edge filter reads), are rendered, without colour; their
  /// depth, material and cloth mask are the full render's, elsewhere depth is 0, material
  /// kNothing and colour black. For callers that back-project the cloth only, such as
  /// FitToPoints' synthetic views: the table, the floor and the shading are most of a render.
  bool cloth_only = false;
  uint64_t seed = 0;            ///< noise seed
  double depth_noise_base = 0.0008;  ///< depth std at zero range, m
  double depth_noise_quad = 0.0012;  ///< depth std growth, m per m^2: std = base + quad z^2
  double grazing_cos_lost = 0.12;     ///< |cos incidence| below this: depth missing
  double grazing_cos_partial = 0.25;  ///< between lost and this: missing with linear probability
  double dropout = 0.001;             ///< probability a depth pixel is missing anyway
  double color_noise = 2.0;           ///< colour noise std, 8-bit levels
  /// Gaussian blur of the colour image (std, pixels): optics and the colour-to-depth
  /// registration resampling soften edges on a real sensor. Applied only with noise.
  double color_blur = 0.8;
  TableTexture table_texture = TableTexture::kWood;
  double table_x_min = -0.40, table_x_max = 0.50;  ///< table top extent, world m
  double table_y_min = -0.60, table_y_max = 0.60;
  double floor_z = -0.75;                           ///< floor height, m
  double max_range = 3.86;                          ///< beyond this depth is missing, m
  cv::Vec3b cloth_bgr = cv::Vec3b(185, 95, 40);     ///< cloth base colour (blue)
  ArmGeometry arm;
  void Validate() const;
};

struct RgbdFrame {
  cv::Mat color;     ///< CV_8UC3 BGR
  cv::Mat depth;     ///< CV_16UC1, camera z in depth units, 0 = missing
  cv::Mat material;  ///< CV_8UC1 SceneMaterial per pixel (noise-free)
  cv::Mat cloth_mask;  ///< CV_8UC1, 255 where the cloth is visible (the true silhouette)
};

/// Renders the cloth (32x32 grid mesh, world meters) and hands at `grippers` (world meters;
/// non-finite entries are skipped). Throws InputError on a bad mesh.
RgbdFrame RenderRgbd(const Points& cloth, const std::vector<Eigen::Vector3d>& grippers,
                     const Camera& camera, const RgbdOptions& options = {});

}  // namespace refold::perception
