#include "perception/camera.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace refold::perception {

void Camera::Validate() const {
  // The bounds are those of docs/reliability.md: beyond them a camera is a typo or a hostile
  // file, and the rays it gives are no use (fx = 1e308 makes every back-projection 0).
  auto fail = [](const std::string& m) { throw std::invalid_argument("camera: " + m); };
  if (width <= 0 || width > 16384) fail("width must be in [1, 16384]");
  if (height <= 0 || height > 16384) fail("height must be in [1, 16384]");
  if (!(fx > 0 && fx <= 1e6)) fail("fx must be in (0, 1e6] pixels");
  if (!(fy > 0 && fy <= 1e6)) fail("fy must be in (0, 1e6] pixels");
  if (!(std::abs(cx) <= 1e6)) fail("cx must be in [-1e6, 1e6] pixels");
  if (!(std::abs(cy) <= 1e6)) fail("cy must be in [-1e6, 1e6] pixels");
  if (!(depth_unit >= 1e-6 && depth_unit <= 1)) fail("depth_unit must be in [1e-6, 1] meters");
  const Eigen::Matrix4d& m = camera_to_world.matrix();
  if (!m.allFinite()) fail("camera_to_world must be finite");
  if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
    fail("camera_to_world's bottom row must be [0, 0, 0, 1]");
  }
  if (!(m.col(3).head<3>().cwiseAbs().maxCoeff() <= 100)) {
    fail("camera_to_world's translation must be within 100 m of the world origin");
  }
  const Eigen::Matrix3d r = camera_to_world.linear();
  if ((r * r.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 || r.determinant() < 0) {
    fail("camera_to_world rotation must be orthonormal and right-handed");
  }
}

Eigen::Vector3d Camera::Project(const Eigen::Vector3d& world) const {
  Eigen::Vector3d c = WorldToCamera(world);
  return {fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy, c.z()};
}

Eigen::Vector3d Camera::BackProject(double x, double y, double z) const {
  Eigen::Vector3d c((x - cx) / fx * z, (y - cy) / fy * z, z);
  return camera_to_world * c;
}

Camera Camera::Scaled(double s) const {
  Camera c = *this;
  c.width = std::max(1, static_cast<int>(std::lround(width * s)));
  c.height = std::max(1, static_cast<int>(std::lround(height * s)));
  c.fx = fx * s;
  c.fy = fy * s;
  // pixel centres at integer coordinates: x_s = (x + 0.5) s - 0.5
  c.cx = (cx + 0.5) * s - 0.5;
  c.cy = (cy + 0.5) * s - 0.5;
  return c;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target) {
  Eigen::Vector3d f = (target - position).normalized();
  Eigen::Vector3d up(0, 0, 1);
  Eigen::Vector3d r = f.cross(up);
  if (r.norm() < 1e-9) r = Eigen::Vector3d(0, -1, 0);  // looking straight down
  r.normalize();
  Eigen::Vector3d d = f.cross(r);  // image down
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = r;
  t.linear().col(1) = d;
  t.linear().col(2) = f;
  t.translation() = position;
  return t;
}

Camera DefaultCamera() {
  Camera c;
  c.camera_to_world = LookAt(Eigen::Vector3d(-0.6, 0.0, 0.6), Eigen::Vector3d::Zero());
  return c;
}

namespace {

const nlohmann::json& Field(const nlohmann::json& j, const std::string& name,
                            const std::string& path) {
  auto it = j.find(name);
  if (it == j.end()) throw InputError(path + ": missing field '" + name + "'");
  return *it;
}

double Number(const nlohmann::json& j, const std::string& name, const std::string& path) {
  const auto& v = Field(j, name, path);
  if (!v.is_number()) throw InputError(path + ": field '" + name + "' must be a number");
  double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(path + ": field '" + name + "' is not finite");
  return x;
}

}  // namespace

Camera ReadCameraJson(const std::string& path) {
  // a camera is a few hundred bytes; 1 MiB leaves room for comments and extra fields
  std::string text = ReadInputFile(path, 1ull << 20, "camera JSON file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for 1e99999
    throw InputError(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!j.is_object()) throw InputError(path + ": expected a JSON object");
  Camera c;
  double w = Number(j, "width", path), h = Number(j, "height", path);
  if (w != std::floor(w) || w <= 0) throw InputError(path + ": field 'width' must be a positive integer");
  if (h != std::floor(h) || h <= 0) throw InputError(path + ": field 'height' must be a positive integer");
  c.width = static_cast<int>(w);
  c.height = static_cast<int>(h);
  c.fx = Number(j, "fx", path);
  c.fy = Number(j, "fy", path);
  c.cx = Number(j, "cx", path);
  c.cy = Number(j, "cy", path);
  if (j.contains("depth_unit")) c.depth_unit = Number(j, "depth_unit", path);
  const auto& m = Field(j, "camera_to_world", path);
  if (!m.is_array() || m.size() != 4) {
    throw InputError(path + ": field 'camera_to_world' must be a 4x4 nested array");
  }
  Eigen::Matrix4d t;
  for (int r = 0; r < 4; ++r) {
    if (!m[r].is_array() || m[r].size() != 4) {
      throw InputError(path + ": field 'camera_to_world' must be a 4x4 nested array");
    }
    for (int k = 0; k < 4; ++k) {
      if (!m[r][k].is_number()) {
        throw InputError(path + ": field 'camera_to_world' must hold numbers");
      }
      t(r, k) = m[r][k].get<double>();
    }
  }
  c.camera_to_world.matrix() = t;
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(path + ": " + e.what());
  }
  return c;
}

void WriteCameraJson(const std::string& path, const Camera& camera,
                     const std::string& extra_json) {
  nlohmann::json j = extra_json.empty() ? nlohmann::json::object()
                                        : nlohmann::json::parse(extra_json);
  j["width"] = camera.width;
  j["height"] = camera.height;
  j["fx"] = camera.fx;
  j["fy"] = camera.fy;
  j["cx"] = camera.cx;
  j["cy"] = camera.cy;
  j["depth_unit"] = camera.depth_unit;
  auto& m = j["camera_to_world"] = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int k = 0; k < 4; ++k) row.push_back(camera.camera_to_world.matrix()(r, k));
    m.push_back(row);
  }
  j["convention"] =
      "pinhole, OpenCV camera frame (x right, y down, z forward); pixel centres at integer "
      "coordinates; depth = camera z in depth_unit meters; colour registered to depth; "
      "p_world = camera_to_world * p_camera";
  AtomicWriteString(path, j.dump(2) + "\n");
}

}  // namespace refold::perception
