#include "perception/training_input.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/rng.h"
#include "perception/raster.h"

namespace refold::perception {

void VisibilityOptions::Validate() const {
  if (!(focal > 0)) throw std::invalid_argument("VisibilityOptions.focal must be positive");
  if (max_side < 16) throw std::invalid_argument("VisibilityOptions.max_side must be >= 16");
  if (!(tolerance >= 0)) throw std::invalid_argument("VisibilityOptions.tolerance must be >= 0");
  arm.Validate();
}

void TrainingInputOptions::Validate() const {
  auto fail = [](const std::string& m) {
    throw std::invalid_argument("TrainingInputOptions." + m);
  };
  if (!camera_position.allFinite()) fail("camera_position must be finite");
  if (!(camera_offset.array() >= 0).all()) fail("camera_offset must be >= 0 on each axis");
  if (duplicates < 1 || duplicates > 64) fail("duplicates must be in [1, 64]");
  if (!(noise_std >= 0)) fail("noise_std must be >= 0");
  if (!(mirror_probability >= 0 && mirror_probability <= 1)) {
    fail("mirror_probability must be in [0, 1]");
  }
  if (!(rotation_max_deg >= 0 && rotation_max_deg <= 180)) fail("rotation_max_deg must be in [0, 180]");
  if (!(tilt_max_deg >= 0 && tilt_max_deg <= 45)) fail("tilt_max_deg must be in [0, 45]");
  if (!(z_shift_max >= 0)) fail("z_shift_max must be >= 0");
  if (!(heading_jitter_deg >= 0 && heading_jitter_deg <= 45)) fail("heading_jitter_deg must be in [0, 45]");
  visibility.Validate();
}

namespace {

// camera looking from `c` at `target`, OpenCV axes; returns world->camera rotation rows
Eigen::Matrix3d LookRotation(const Eigen::Vector3d& c, const Eigen::Vector3d& target) {
  Eigen::Vector3d f = (target - c).normalized();
  Eigen::Vector3d r = f.cross(Eigen::Vector3d(0, 0, 1));
  if (r.norm() < 1e-9) r = Eigen::Vector3d(0, -1, 0);
  r.normalize();
  Eigen::Vector3d d = f.cross(r);
  Eigen::Matrix3d m;
  m.row(0) = r;
  m.row(1) = d;
  m.row(2) = f;
  return m;
}

}  // namespace

std::vector<uint8_t> VisibleVertices(const Points& mesh,
                                     const std::vector<Eigen::Vector3d>& grippers,
                                     const Eigen::Vector3d& camera_centre,
                                     const VisibilityOptions& options) {
  CheckGridMesh(mesh, "mesh");
  options.Validate();
  const auto& faces = GridFaces();
  const Eigen::Vector3d centroid = mesh.colwise().mean().cast<double>().transpose();
  const Eigen::Matrix3d rot = LookRotation(camera_centre, centroid);
  // camera coordinates of the vertices
  Eigen::Matrix<double, kVertices, 3> cam;
  for (int v = 0; v < kVertices; ++v) {
    cam.row(v) = (rot * (mesh.row(v).cast<double>().transpose() - camera_centre)).transpose();
  }
  const double near = 0.02;
  double xmin = 1e30, xmax = -1e30, ymin = 1e30, ymax = -1e30;
  for (int v = 0; v < kVertices; ++v) {
    if (cam(v, 2) <= near) continue;
    double x = cam(v, 0) / cam(v, 2), y = cam(v, 1) / cam(v, 2);
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
    ymin = std::min(ymin, y);
    ymax = std::max(ymax, y);
  }
  std::vector<uint8_t> visible(kVertices, 0);
  if (xmin > xmax) return visible;  // everything behind the camera
  double f = options.focal;
  const double span = std::max(xmax - xmin, ymax - ymin) * f;
  if (span > options.max_side - 4) f *= (options.max_side - 4) / span;
  auto proj = [&](const Eigen::Vector3d& c) {
    return Eigen::Vector3f(static_cast<float>(f * c.x() / c.z()),
                           static_cast<float>(f * c.y() / c.z()), static_cast<float>(c.z()));
  };
  const int x0 = static_cast<int>(std::floor(xmin * f)) - 1,
            y0 = static_cast<int>(std::floor(ymin * f)) - 1;
  const int x1 = static_cast<int>(std::ceil(xmax * f)) + 1,
            y1 = static_cast<int>(std::ceil(ymax * f)) + 1;
  ZBuffer zb;
  zb.Reset(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  std::vector<Eigen::Vector3f> pv(kVertices);
  for (int v = 0; v < kVertices; ++v) pv[v] = proj(cam.row(v).transpose());
  for (size_t k = 0; k < faces.size(); ++k) {
    zb.DrawTriangle(pv[faces[k][0]], pv[faces[k][1]], pv[faces[k][2]], static_cast<int32_t>(k),
                    static_cast<float>(near));
  }
  if (options.hand_occlusion) {
    std::vector<SceneTriangle> hands;
    for (const auto& g : FiniteGrippers(grippers)) AppendHandTriangles(g, options.arm, &hands);
    const int32_t hand_id = static_cast<int32_t>(faces.size());
    for (const auto& t : hands) {
      Eigen::Vector3f a = proj(rot * (t.v[0] - camera_centre)),
                      b = proj(rot * (t.v[1] - camera_centre)),
                      c = proj(rot * (t.v[2] - camera_centre));
      zb.DrawTriangle(a, b, c, hand_id, static_cast<float>(near));
    }
  }
  const float tol = static_cast<float>(options.tolerance);
  for (int v = 0; v < kVertices; ++v) {
    if (pv[v].z() <= near) continue;
    const int px = static_cast<int>(std::lround(pv[v].x())),
              py = static_cast<int>(std::lround(pv[v].y()));
    if (!zb.Contains(px, py)) continue;
    const int32_t id = zb.Id(px, py);
    bool vis = false;
    if (id >= 0 && id < static_cast<int32_t>(faces.size())) {
      const auto& fc = faces[id];
      vis = fc[0] == v || fc[1] == v || fc[2] == v;
    }
    if (!vis) vis = pv[v].z() <= zb.Depth(px, py) + tol;
    visible[v] = vis ? 1 : 0;
  }
  return visible;
}

Points MirrorX(const Points& p) {
  Points m = p;
  m.col(0) *= -1.0f;
  return m;
}

Points RotateZ(const Points& p, double radians) {
  const float c = static_cast<float>(std::cos(radians)), s = static_cast<float>(std::sin(radians));
  Points r(p.rows(), 3);
  r.col(0) = c * p.col(0) - s * p.col(1);
  r.col(1) = s * p.col(0) + c * p.col(1);
  r.col(2) = p.col(2);
  return r;
}

namespace {

// Every scalar draw of a sample, in a fixed order, into `out`; returns the heading jitter (deg).
double DrawAugmentation(uint64_t seed, const TrainingInputOptions& options, TrainingInput* out) {
  Rng rng(seed, 0);
  Eigen::Vector3d offset;
  for (int k = 0; k < 3; ++k) offset[k] = rng.Uniform(-1.0, 1.0) * options.camera_offset[k];
  const double u_mirror = rng.Uniform();
  out->rotation_deg = rng.Uniform(-1.0, 1.0) * options.rotation_max_deg;
  out->tilt_x_deg = rng.Uniform(-1.0, 1.0) * options.tilt_max_deg;
  out->tilt_y_deg = rng.Uniform(-1.0, 1.0) * options.tilt_max_deg;
  out->z_shift = rng.Uniform() * options.z_shift_max;
  const double jitter = rng.Uniform(-1.0, 1.0) * options.heading_jitter_deg;
  out->camera_centre = options.camera_position + offset;
  out->mirrored = u_mirror < options.mirror_probability;
  return jitter;
}

// The vertices the offset camera sees (all without occlusion), before any centring.
Points VisiblePart(const Points& mesh, const std::vector<Eigen::Vector3d>& grippers,
                   const TrainingInputOptions& options, TrainingInput* out) {
  if (options.occlusion) {
    out->visible = VisibleVertices(mesh, grippers, out->camera_centre, options.visibility);
  } else {
    out->visible.assign(kVertices, 1);
  }
  Points vis(kVertices, 3);
  int n = 0;
  for (int v = 0; v < kVertices; ++v) {
    if (out->visible[v]) vis.row(n++) = mesh.row(v);
  }
  vis.conservativeResize(n, 3);
  out->visible_count = n;
  return vis;
}

// Each point `duplicates` times with independent noise (the input only).
Points NoisyDuplicates(const Points& in, uint64_t seed, const TrainingInputOptions& options) {
  const int n = static_cast<int>(in.rows()), k = options.duplicates;
  Points pts(n * k, 3);
  Rng noise(seed, 1);
  const float sd = static_cast<float>(options.noise_std);
  for (int r = 0; r < n; ++r) {
    for (int d = 0; d < k; ++d) {
      const int row = r * k + d;
      for (int c = 0; c < 3; ++c) {
        pts(row, c) = in(r, c) + (sd > 0 ? sd * static_cast<float>(noise.Normal()) : 0.0f);
      }
    }
  }
  return pts;
}

// Tilt about X then Y through the origin (or, keeping the footprint, the XY centroid with
// nothing under the table), then the z-shift (the input only).
void TiltAndShift(const TrainingInput& out, const TrainingInputOptions& options, Points* points) {
  Points& pts = *points;
  if (out.tilt_x_deg != 0 || out.tilt_y_deg != 0) {
    const double ax = out.tilt_x_deg * M_PI / 180.0, ay = out.tilt_y_deg * M_PI / 180.0;
    Eigen::Matrix3f r = (Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()))
                            .toRotationMatrix()
                            .cast<float>();
    Eigen::RowVector3f pivot = Eigen::RowVector3f::Zero();
    if (options.keep_footprint) pivot.head<2>() = pts.leftCols(2).colwise().mean();
    pts = (((pts.rowwise() - pivot) * r.transpose()).rowwise() + pivot).eval();
    if (options.keep_footprint) pts.col(2) = pts.col(2).cwiseMax(0.0f);
  }
  pts.col(2).array() += static_cast<float>(out.z_shift);
}

}  // namespace

TrainingInput SynthesizeTrainingInput(const Points& mesh,
                                      const std::vector<Eigen::Vector3d>& grippers, uint64_t seed,
                                      const TrainingInputOptions& options) {
  CheckGridMesh(mesh, "mesh");
  options.Validate();
  TrainingInput out;
  const double jitter = DrawAugmentation(seed, options, &out);
  const Points vis = VisiblePart(mesh, grippers, options, &out);
  const int n = out.visible_count;
  out.frame = VtmFrame(n > 0 ? vis : mesh);
  Points in = out.frame.ToNormalized(vis);
  Points tgt = out.frame.ToNormalized(mesh);
  // the table origin and the grippers (0 for a free hand) go where the target goes
  Points probes = Points::Zero(3, 3);
  std::array<bool, 2> holding = {false, false};
  for (size_t h = 0; h < 2 && h < grippers.size(); ++h) {
    holding[h] = grippers[h].allFinite();
    if (holding[h]) probes.row(1 + h) = grippers[h].cast<float>().transpose();
  }
  probes = out.frame.ToNormalized(probes);
  // mirroring and rotation: input and target alike, then re-centre on the input's XY box
  if (out.mirrored) {
    in = MirrorX(in);
    tgt = MirrorX(tgt);
    probes = MirrorX(probes);
  }
  if (out.rotation_deg != 0) {
    const double a = out.rotation_deg * M_PI / 180.0;
    in = RotateZ(in, a);
    tgt = RotateZ(tgt, a);
    probes = RotateZ(probes, a);
  }
  {
    Eigen::Vector2d c = XyBoxCentre(n > 0 ? in : tgt);
    Eigen::RowVector3f shift(static_cast<float>(c.x()), static_cast<float>(c.y()), 0.0f);
    in.rowwise() -= shift;
    tgt.rowwise() -= shift;
    probes.rowwise() -= shift;
  }
  out.target = tgt;
  auto keep_probes = [&] {
    out.origin = probes.row(0).head<2>().transpose();
    for (int h = 0; h < 2; ++h) {
      out.grippers[h] = holding[h] ? Eigen::Vector3f(probes.row(1 + h).transpose())
                                   : Eigen::Vector3f::Constant(NAN);
    }
  };
  if (n == 0) {
    keep_probes();
    out.input_points.resize(0, 3);
    return out;
  }
  Points pts = NoisyDuplicates(in, seed, options);
  TiltAndShift(out, options, &pts);
  if (options.canonical_heading) {
    out.heading = CanonicalHeading::Of(pts, jitter * M_PI / 180.0);
    pts = out.heading.Apply(pts);
    out.target = out.heading.Apply(out.target);
    probes = out.heading.Apply(probes);
  }
  keep_probes();
  out.voxels = Voxelize(pts);
  out.input_points = std::move(pts);
  return out;
}

VtmHints TrainingInput::Hints(const std::array<int, 2>& grasped) const {
  return MakeVtmHints(origin, {{{grasped[0], grippers[0]}, {grasped[1], grippers[1]}}});
}

}  // namespace refold::perception
