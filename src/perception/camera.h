#pragma once
// The pinhole depth camera of the hardware setup (docs/perception.md): intrinsics, the pose of
// the camera in the world frame, JSON I/O. Camera frame as in OpenCV: x right, y down, z along
// the optical axis; pixel (c, r) has its centre at image coordinates (c, r); depth images hold
// the z coordinate in the camera frame (what a time-of-flight camera such as the Azure Kinect
// reports), 16-bit millimetres. Colour images are registered to the depth image (same size).

#include <Eigen/Dense>
#include <string>

namespace refold::perception {

struct Camera {
  int width = 640;     ///< pixels (Azure Kinect NFOV unbinned)
  int height = 576;    ///< pixels
  double fx = 417.0;   ///< focal length, pixels (75 deg horizontal FOV at 640 px)
  double fy = 452.0;   ///< focal length, pixels (65 deg vertical FOV at 576 px)
  double cx = 319.5;   ///< principal point, pixels
  double cy = 287.5;   ///< principal point, pixels
  double depth_unit = 0.001;  ///< meters per depth-image unit (millimetres)
  /// Camera-to-world transform: p_world = camera_to_world * p_camera.
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();

  /// Throws std::invalid_argument naming the field when a value is out of range.
  void Validate() const;

  Eigen::Vector3d Centre() const { return camera_to_world.translation(); }
  Eigen::Vector3d WorldToCamera(const Eigen::Vector3d& w) const {
    return camera_to_world.inverse() * w;
  }
  /// Image coordinates (x = column, y = row) and camera depth of a world point.
  Eigen::Vector3d Project(const Eigen::Vector3d& world) const;
  /// The world point at pixel (x, y) with camera depth z (meters).
  Eigen::Vector3d BackProject(double x, double y, double z) const;
  /// The same camera with the image scaled by `s` (intrinsics scaled, pose unchanged).
  Camera Scaled(double s) const;
};

/// The robot stands on the +x side of the table, facing -x; the camera is across from it.
/// `position` is where the camera is (world, meters), `target` the point it looks at; image
/// rows run towards the camera (the image's "down" is the world direction back to the camera).
Eigen::Isometry3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target);

/// The default camera: Azure-Kinect-like NFOV intrinsics at (-0.6, 0, 0.6) m, looking at the
/// world origin (the centre of the flat cloth): 0.85 m away, 45 degrees down.
Camera DefaultCamera();

/// JSON: {"width", "height", "fx", "fy", "cx", "cy", "camera_to_world": 4x4 row-major nested
/// array} and optional "depth_unit" (default 0.001). Throws InputError naming the file and the
/// field when a field is missing or has the wrong type or value.
Camera ReadCameraJson(const std::string& path);
/// Writes atomically; `extra` (a JSON object as text, may be empty) is merged in, e.g. the
/// calibration summary.
void WriteCameraJson(const std::string& path, const Camera& camera,
                     const std::string& extra_json = "");

}  // namespace refold::perception
