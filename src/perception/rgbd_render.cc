#include "perception/rgbd_render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/rng.h"
#include "perception/raster.h"

namespace refold::perception {

void RgbdOptions::Validate() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("RgbdOptions." + m); };
  if (cloth_only && noise) fail("cloth_only needs noise off (the noise draws run over every pixel)");
  if (!(depth_noise_base >= 0)) fail("depth_noise_base must be >= 0");
  if (!(depth_noise_quad >= 0)) fail("depth_noise_quad must be >= 0");
  if (!(grazing_cos_lost >= 0 && grazing_cos_lost <= grazing_cos_partial &&
        grazing_cos_partial <= 1)) {
    fail("grazing_cos_lost <= grazing_cos_partial must lie in [0, 1]");
  }
  if (!(dropout >= 0 && dropout < 1)) fail("dropout must be in [0, 1)");
  if (!(color_noise >= 0)) fail("color_noise must be >= 0");
  if (!(color_blur >= 0 && color_blur <= 10)) fail("color_blur must be in [0, 10]");
  if (!(table_x_min < table_x_max && table_y_min < table_y_max)) fail("table extent is empty");
  if (!(floor_z < 0)) fail("floor_z must be below the table (< 0)");
  if (!(max_range > 0)) fail("max_range must be positive");
  arm.Validate();
}

namespace {

// triangles with a vertex nearer the camera than this (m) are not drawn (ZBuffer::DrawTriangle)
constexpr float kNearPlane = 0.02f;

struct Tri {
  Eigen::Vector3d v[3];   // world
  Eigen::Vector3d n;      // world unit normal
  SceneMaterial material;
  int cloth_face = -1;    // index into GridFaces() for cloth triangles
};

double WoodShade(double x, double y) {
  // grain along x with slow waviness, and plank seams every 12 cm along y
  double w = y * 90.0 + 2.0 * std::sin(x * 9.0 + y * 3.0) + 0.7 * std::sin(x * 31.0);
  double grain = 0.5 + 0.5 * std::sin(w);
  double plank = std::fmod(std::abs(y + 10.0 * 0.12), 0.12);
  double seam = (plank < 0.002 || plank > 0.118) ? 0.75 : 1.0;
  return (0.86 + 0.14 * grain * grain) * seam;
}

cv::Vec3b Shade(const cv::Vec3d& bgr, double s) {
  return cv::Vec3b(cv::saturate_cast<uint8_t>(bgr[0] * s), cv::saturate_cast<uint8_t>(bgr[1] * s),
                   cv::saturate_cast<uint8_t>(bgr[2] * s));
}

// The scene as triangles: the table and floor planes (kept for their materials; pixels
// intersect the planes directly), the cloth's faces and the hands.
struct Scene {
  std::vector<Tri> tris;
  int first_cloth = 0;                         // tris[first_cloth + k] is cloth face k
  std::vector<Eigen::Vector3d> vertex_normals;  // the cloth's, area weighted, unit
};

Scene BuildScene(const Points& cloth, const std::vector<Eigen::Vector3d>& grippers,
                 const RgbdOptions& options) {
  const auto& faces = GridFaces();
  Scene scene;
  auto add = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                 SceneMaterial m, int face) {
    Tri t;
    t.v[0] = a;
    t.v[1] = b;
    t.v[2] = c;
    Eigen::Vector3d n = (b - a).cross(c - a);
    t.n = n.norm() > 0 ? n.normalized() : Eigen::Vector3d(0, 0, 1);
    t.material = m;
    t.cloth_face = face;
    scene.tris.push_back(t);
  };
  {
    Eigen::Vector3d a(options.table_x_min, options.table_y_min, 0),
        b(options.table_x_max, options.table_y_min, 0), c(options.table_x_max, options.table_y_max, 0),
        d(options.table_x_min, options.table_y_max, 0);
    add(a, b, c, SceneMaterial::kTable, -1);
    add(a, c, d, SceneMaterial::kTable, -1);
    const double f = 6.0, z = options.floor_z;
    add({-f, -f, z}, {f, -f, z}, {f, f, z}, SceneMaterial::kFloor, -1);
    add({-f, -f, z}, {f, f, z}, {-f, f, z}, SceneMaterial::kFloor, -1);
  }
  scene.first_cloth = static_cast<int>(scene.tris.size());
  for (size_t k = 0; k < faces.size(); ++k) {
    const auto& f = faces[k];
    add(cloth.row(f[0]).cast<double>().transpose(), cloth.row(f[1]).cast<double>().transpose(),
        cloth.row(f[2]).cast<double>().transpose(), SceneMaterial::kCloth, static_cast<int>(k));
  }
  std::vector<SceneTriangle> hands;
  for (const auto& g : FiniteGrippers(grippers)) AppendHandTriangles(g, options.arm, &hands);
  for (const auto& h : hands) add(h.v[0], h.v[1], h.v[2], h.material, -1);
  // smooth cloth vertex normals (area weighted), oriented per pixel towards the camera later
  scene.vertex_normals.assign(kVertices, Eigen::Vector3d::Zero());
  for (size_t k = 0; k < faces.size(); ++k) {
    const Tri& t = scene.tris[scene.first_cloth + k];
    Eigen::Vector3d n = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]);
    for (int i = 0; i < 3; ++i) scene.vertex_normals[faces[k][i]] += n;
  }
  for (auto& n : scene.vertex_normals) n = n.norm() > 0 ? n.normalized() : Eigen::Vector3d(0, 0, 1);
  return scene;
}

// The cloth and the hands through a z-buffer (ids: indices into scene.tris); the table and
// floor planes are intersected per pixel (NearestSurface), so no vertex lies behind the camera.
ZBuffer RasterizeClothAndHands(const Scene& scene, const Camera& camera) {
  const Eigen::Isometry3d w2c = camera.camera_to_world.inverse();
  auto project = [&](const Eigen::Vector3d& w) {
    Eigen::Vector3d c = w2c * w;
    return Eigen::Vector3f(static_cast<float>(camera.fx * c.x() / c.z() + camera.cx),
                           static_cast<float>(camera.fy * c.y() / c.z() + camera.cy),
                           static_cast<float>(c.z()));
  };
  std::vector<std::array<Eigen::Vector3f, 3>> projected;
  projected.reserve(scene.tris.size() - scene.first_cloth);
  // the buffer covers only the pixels the triangles can reach (a flat cloth spans 4 % of the
  // frame): clearing and scanning the whole frame cost ~1 ms a synthetic view, nine of which
  // make an RGBD estimate (estimate/point_fit.h)
  float lo_x = std::numeric_limits<float>::infinity(), lo_y = lo_x, hi_x = -lo_x, hi_y = -lo_x;
  for (size_t t = scene.first_cloth; t < scene.tris.size(); ++t) {
    const Tri& tr = scene.tris[t];
    projected.push_back({project(tr.v[0]), project(tr.v[1]), project(tr.v[2])});
    for (const Eigen::Vector3f& v : projected.back()) {
      if (!(v.z() > kNearPlane)) continue;  // DrawTriangle skips the triangle
      lo_x = std::min(lo_x, v.x()), hi_x = std::max(hi_x, v.x());
      lo_y = std::min(lo_y, v.y()), hi_y = std::max(hi_y, v.y());
    }
  }
  ZBuffer zb;
  if (lo_x <= hi_x && lo_y <= hi_y) {
    const int x0 = static_cast<int>(std::clamp(std::floor(lo_x), 0.0f, float(camera.width)));
    const int y0 = static_cast<int>(std::clamp(std::floor(lo_y), 0.0f, float(camera.height)));
    const int x1 = static_cast<int>(std::clamp(std::ceil(hi_x) + 1, 0.0f, float(camera.width)));
    const int y1 = static_cast<int>(std::clamp(std::ceil(hi_y) + 1, 0.0f, float(camera.height)));
    zb.Reset(x0, y0, x1 - x0, y1 - y0);
  }
  for (size_t t = scene.first_cloth; t < scene.tris.size(); ++t) {
    const auto& v = projected[t - scene.first_cloth];
    zb.DrawTriangle(v[0], v[1], v[2], static_cast<int32_t>(t), kNearPlane);
  }
  return zb;
}

// The surface seen along the ray `rw` (world direction, not normalized, camera depth 1):
// the z-buffer's triangle `id` at depth `z`, unless the table (z = 0 inside its extent; a
// cloth lying on it within 1 mm wins the tie) or else the floor is nearer. id -1: nothing.
void NearestSurface(const Eigen::Vector3d& origin, const Eigen::Vector3d& rw,
                    const RgbdOptions& options, int32_t* id, double* z) {
  if (!(rw.z() < -1e-12)) return;
  double t = -origin.z() / rw.z();  // camera depth of the table plane
  const Eigen::Vector3d p = origin + t * rw;
  int plane = 0;
  if (!(p.x() >= options.table_x_min && p.x() <= options.table_x_max &&
        p.y() >= options.table_y_min && p.y() <= options.table_y_max)) {
    t = (options.floor_z - origin.z()) / rw.z();
    plane = 2;
  }
  if (!(*id >= 0 && *z <= t + 0.001)) {
    *id = plane;
    *z = t;
  }
}

// A cloth point's smooth normal and geodesic (u, v) from its barycentric coordinates in
// triangle t (which serve the shading and the grazing-angle dropout only).
void ClothPointGeometry(const Tri& t, const Eigen::Vector3d& p, const Scene& scene,
                        Eigen::Vector3d* n, Eigen::Vector2d* uv) {
  Eigen::Vector3d e1 = t.v[1] - t.v[0], e2 = t.v[2] - t.v[0], d = p - t.v[0];
  double d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2), dp1 = d.dot(e1), dp2 = d.dot(e2);
  double den = d11 * d22 - d12 * d12;
  double b1 = den > 0 ? (d22 * dp1 - d12 * dp2) / den : 0.0;
  double b2 = den > 0 ? (d11 * dp2 - d12 * dp1) / den : 0.0;
  double b0 = 1.0 - b1 - b2;
  const auto& f = GridFaces()[t.cloth_face];
  const auto& vn = scene.vertex_normals;
  Eigen::Vector3d sn = b0 * vn[f[0]] + b1 * vn[f[1]] + b2 * vn[f[2]];
  if (sn.norm() > 1e-9) *n = sn.normalized();
  *uv = b0 * Geodesic(f[0]) + b1 * Geodesic(f[1]) + b2 * Geodesic(f[2]);
}

// The colour of `material` at world point p, lit by `shade` (Lambert + ambient).
cv::Vec3b SurfaceColor(SceneMaterial material, const Eigen::Vector3d& p, const Eigen::Vector2d& uv,
                       double shade, const RgbdOptions& options) {
  static const cv::Vec3d wood(85, 145, 195);
  switch (material) {
    case SceneMaterial::kTable:
      if (options.table_texture == TableTexture::kWood) return Shade(wood, shade * WoodShade(p.x(), p.y()));
      {
        int cx = static_cast<int>(std::floor(p.x() / 0.05)), cy = static_cast<int>(std::floor(p.y() / 0.05));
        return Shade(((cx + cy) & 1) ? cv::Vec3d(200, 200, 200) : cv::Vec3d(110, 110, 110), shade);
      }
    case SceneMaterial::kFloor: return Shade(cv::Vec3d(55, 55, 60), shade);
    case SceneMaterial::kCloth: {
      // faint weave: thin darker lines every 1/12 of the geodesic range
      double su = std::abs(std::sin(uv.x() * 6.0 * M_PI)), sv = std::abs(std::sin(uv.y() * 6.0 * M_PI));
      double weave = 0.93 + 0.07 * std::min(1.0, 4.0 * std::min(su, sv));
      const cv::Vec3d cloth(options.cloth_bgr[0], options.cloth_bgr[1], options.cloth_bgr[2]);
      return Shade(cloth, shade * weave);
    }
    case SceneMaterial::kGripper: return Shade(cv::Vec3d(70, 72, 75), shade);
    case SceneMaterial::kArm: return Shade(cv::Vec3d(175, 178, 180), shade);
    default: return cv::Vec3b(0, 0, 0);
  }
}

// cloth_only: the covered pixels and their 4-neighbours, whose depth the back-projection's
// edge filter compares with; the rectangle `roi` (the z-buffer's, one pixel wider) holds them all
cv::Mat PixelsNearTheCloth(const ZBuffer& zb, const Camera& camera, const cv::Rect& roi) {
  cv::Mat needed = cv::Mat::zeros(camera.height, camera.width, CV_8UC1);
  cv::Mat covered(roi.height, roi.width, CV_8UC1, cv::Scalar(0));
  for (int y = roi.y; y < roi.y + roi.height; ++y) {
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      covered.at<uint8_t>(y - roi.y, x - roi.x) = zb.Contains(x, y) && zb.Id(x, y) >= 0;
    }
  }
  cv::Mat part = needed(roi);
  cv::dilate(covered, part, cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3)));
  return needed;
}

}  // namespace

RgbdFrame RenderRgbd(const Points& cloth, const std::vector<Eigen::Vector3d>& grippers,
                     const Camera& camera, const RgbdOptions& options) {
  CheckGridMesh(cloth, "cloth mesh");
  camera.Validate();
  options.Validate();
  const Scene scene = BuildScene(cloth, grippers, options);
  const ZBuffer zb = RasterizeClothAndHands(scene, camera);

  RgbdFrame out;
  out.color.create(camera.height, camera.width, CV_8UC3);
  out.depth.create(camera.height, camera.width, CV_16UC1);
  out.material.create(camera.height, camera.width, CV_8UC1);
  out.cloth_mask.create(camera.height, camera.width, CV_8UC1);
  Rng rng(options.seed, 0x5eed);
  const Eigen::Vector3d light = Eigen::Vector3d(0.25, 0.35, 1.0).normalized();
  const Eigen::Matrix3d rot = camera.camera_to_world.linear();
  const Eigen::Vector3d origin = camera.camera_to_world.translation();
  // the pixels to shade: all, or with cloth_only those near the cloth (the rest stay black)
  cv::Rect roi(0, 0, camera.width, camera.height);
  cv::Mat needed;
  if (options.cloth_only) {
    roi = cv::Rect(zb.x0() - 1, zb.y0() - 1, zb.width() + 2, zb.height() + 2) &
          cv::Rect(0, 0, camera.width, camera.height);
    needed = PixelsNearTheCloth(zb, camera, roi);
    out.color.setTo(cv::Scalar::all(0));
    out.depth.setTo(cv::Scalar(0));
    out.material.setTo(cv::Scalar(static_cast<int>(SceneMaterial::kNothing)));
    out.cloth_mask.setTo(cv::Scalar(0));
  }
  for (int y = roi.y; y < roi.y + roi.height; ++y) {
    auto* crow = out.color.ptr<cv::Vec3b>(y);
    auto* drow = out.depth.ptr<uint16_t>(y);
    auto* mrow = out.material.ptr<uint8_t>(y);
    auto* krow = out.cloth_mask.ptr<uint8_t>(y);
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      const bool drawn = zb.Contains(x, y);
      int32_t id = drawn ? zb.Id(x, y) : -1;
      double z = drawn ? zb.Depth(x, y) : ZBuffer::kFar;
      if (options.cloth_only && !needed.at<uint8_t>(y, x)) {
        crow[x] = cv::Vec3b(0, 0, 0);
        drow[x] = 0;
        mrow[x] = static_cast<uint8_t>(SceneMaterial::kNothing);
        krow[x] = 0;
        continue;
      }
      const Eigen::Vector3d ray_c((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
      NearestSurface(origin, rot * ray_c, options, &id, &z);
      if (id < 0) {
        crow[x] = cv::Vec3b(20, 20, 20);
        drow[x] = 0;
        mrow[x] = 0;
        krow[x] = 0;
        continue;
      }
      const Tri& t = scene.tris[id];
      const Eigen::Vector3d p = camera.camera_to_world * (ray_c * z);
      const Eigen::Vector3d view = (rot * ray_c).normalized();  // from camera to the point
      Eigen::Vector3d n = t.n;
      Eigen::Vector2d uv(0, 0);
      if (t.material == SceneMaterial::kCloth && !options.cloth_only) {
        ClothPointGeometry(t, p, scene, &n, &uv);
      }
      if (n.dot(view) > 0) n = -n;  // two-sided: face the camera
      const double shade = 0.45 + 0.55 * std::max(0.0, n.dot(light));
      cv::Vec3b c = options.cloth_only ? cv::Vec3b(0, 0, 0) : SurfaceColor(t.material, p, uv, shade, options);
      mrow[x] = static_cast<uint8_t>(t.material);
      krow[x] = t.material == SceneMaterial::kCloth ? 255 : 0;
      double depth = z;
      bool lost = depth > options.max_range;
      if (options.noise) {
        for (int k = 0; k < 3; ++k) {
          c[k] = cv::saturate_cast<uint8_t>(c[k] + options.color_noise * rng.Normal());
        }
        const double cosi = std::abs(n.dot(view));
        const double u = rng.Uniform();
        if (cosi < options.grazing_cos_lost) lost = true;
        else if (cosi < options.grazing_cos_partial &&
                 u < (options.grazing_cos_partial - cosi) /
                         (options.grazing_cos_partial - options.grazing_cos_lost)) lost = true;
        if (rng.Uniform() < options.dropout) lost = true;
        depth += (options.depth_noise_base + options.depth_noise_quad * z * z) * rng.Normal();
      }
      crow[x] = c;
      const double units = std::round(depth / camera.depth_unit);
      drow[x] = (lost || units <= 0) ? 0 : static_cast<uint16_t>(std::min(units, 65535.0));
    }
  }
  if (options.noise && options.color_blur > 0) {
    cv::GaussianBlur(out.color, out.color, cv::Size(0, 0), options.color_blur);
  }
  return out;
}

}  // namespace refold::perception
