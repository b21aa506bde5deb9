#include "manip/manipulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/normalize.h"

namespace refold::manip {
namespace {

void CheckGrasp(const Eigen::Vector2d& g, const char* name) {
  if (!std::isfinite(g.x()) || !std::isfinite(g.y()) || std::abs(g.x()) > 1.0 ||
      std::abs(g.y()) > 1.0) {
    std::ostringstream s;
    s << "manipulation: grasp point " << name << " (" << g.x() << ", " << g.y()
      << ") is outside the cloth's geodesic range [-1, 1]";
    throw InputError(s.str());
  }
}

// Height of the release point above the grasp: min(0.2 normalized, k/2).
double ReleaseLift(double k) { return std::min(0.2 / kNormScale, 0.5 * k); }

}  // namespace

Manipulation Manipulation::FromArray(const std::array<double, 6>& v) {
  Manipulation m;
  m.g1 = {v[0], v[1]};
  m.g2 = {v[2], v[3]};
  m.d = {v[4], v[5]};
  CheckGrasp(m.g1, "g1");
  if (std::isnan(v[2]) != std::isnan(v[3])) {
    throw InputError("manipulation: the second grasp point must be two numbers or 'nan nan'");
  }
  if (m.dual()) CheckGrasp(m.g2, "g2");
  if (!std::isfinite(m.d.x()) || !std::isfinite(m.d.y())) {
    throw InputError("manipulation: displacement (DX DY) must be finite");
  }
  if (m.d.norm() > kMaxDisplacement) {
    std::ostringstream s;
    s << "manipulation: displacement (" << m.d.x() << ", " << m.d.y() << ") is longer than "
      << kMaxDisplacement << " normalized units (about 1.4 m)";
    throw InputError(s.str());
  }
  return m;
}

Manipulation Manipulation::Parse(const std::string& text) {
  std::istringstream s(text);
  std::vector<double> v;
  std::string tok;
  while (s >> tok) {
    char* end = nullptr;
    double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') {
      throw InputError("manipulation: '" + tok + "' is not a number (expected \"U1 V1 U2 V2 DX DY\")");
    }
    v.push_back(x);
  }
  if (v.size() != 6) {
    throw InputError("manipulation: expected 6 numbers \"U1 V1 U2 V2 DX DY\" (U2 V2 may be nan), got " +
                     std::to_string(v.size()));
  }
  return FromArray({v[0], v[1], v[2], v[3], v[4], v[5]});
}

std::array<double, 6> Manipulation::ToArray() const {
  return {g1.x(), g1.y(), g2.x(), g2.y(), d.x(), d.y()};
}

std::string Manipulation::ToString() const {
  std::ostringstream s;
  s.precision(6);
  auto a = ToArray();
  for (int i = 0; i < 6; ++i) s << (i ? " " : "") << a[i];
  return s.str();
}

Manipulation Manipulation::Mirrored() const {
  Manipulation m = *this;
  m.g1.x() = -g1.x();
  m.g2.x() = -g2.x();  // NaN stays NaN (one hand)
  m.d.x() = -d.x();
  return m;
}

Manipulation Manipulation::Rotated(int quarter_turns) const {
  const int k = ((quarter_turns % 4) + 4) % 4;
  // (x, y) -> (-y, x) once per quarter turn; exact in floating point (no sin/cos)
  auto turn = [k](Eigen::Vector2d p) {
    for (int i = 0; i < k; ++i) p = Eigen::Vector2d(-p.y(), p.x());
    return p;
  };
  Manipulation m = *this;
  m.g1 = turn(g1);
  if (dual()) m.g2 = turn(g2);
  m.d = turn(d);
  return m;
}

void ArcOptions::Validate() const {
  if (!(speed > 0)) throw std::invalid_argument("ArcOptions.speed must be > 0 (m/s)");
  if (!(frame_time > 0)) throw std::invalid_argument("ArcOptions.frame_time must be > 0 (s)");
  if (settle_frames < 0) throw std::invalid_argument("ArcOptions.settle_frames must be >= 0");
  if (min_frames < 1) throw std::invalid_argument("ArcOptions.min_frames must be >= 1");
  if (!(height_scale > 0) || !(height_scale <= 1)) {
    throw std::invalid_argument("ArcOptions.height_scale must be in (0, 1]");
  }
}

// The circle lies in the vertical plane through grasp and release. In that plane, with t the
// horizontal distance from the grasp (release at t = k) and h the height above grasp.z, the
// centre is at (c, 0) with c = (k^2 + h^2) / (2k) and radius c; the short arc passes over the
// top from angle pi down to atan2(h, k - c).
namespace {
struct ArcGeometry {
  double k = 0, h = 0, c = 0, a0 = 0, a1 = 0;
  Eigen::Vector2d dir = Eigen::Vector2d::Zero();  // unit XY direction grasp -> release
};
ArcGeometry Geometry(const Arc& arc) {
  ArcGeometry g;
  Eigen::Vector2d dxy = (arc.release - arc.grasp).head<2>();
  g.k = dxy.norm();
  g.h = arc.release.z() - arc.grasp.z();
  if (g.k < 1e-12) return g;
  g.dir = dxy / g.k;
  g.c = (g.k * g.k + g.h * g.h) / (2.0 * g.k);
  g.a0 = M_PI;
  g.a1 = std::atan2(g.h, g.k - g.c);
  return g;
}

// The point at angle a of the circle, squashed towards the grasp-release line: at horizontal
// distance `along` from the grasp the line is at height h * along / k.
Eigen::Vector3d CirclePoint(const Arc& arc, const ArcGeometry& g, double a) {
  double along = g.c + g.c * std::cos(a);
  double up = g.c * std::sin(a);
  double line = g.h * along / g.k;
  Eigen::Vector3d p = arc.grasp;
  p.head<2>() += along * g.dir;
  p.z() += line + arc.height_scale * (up - line);
  return p;
}

// A squashed circle is an ellipse, whose length has no closed form: the arc is cut into this
// many equal angles and measured along the chords (relative error ~1e-6).
constexpr int kArcSamples = 512;

// Cumulative chord length at the kArcSamples + 1 equally spaced angles.
std::vector<double> CumulativeLength(const Arc& arc, const ArcGeometry& g) {
  std::vector<double> s(kArcSamples + 1, 0.0);
  Eigen::Vector3d prev = arc.grasp;
  for (int i = 1; i <= kArcSamples; ++i) {
    Eigen::Vector3d p = CirclePoint(arc, g, g.a0 + (g.a1 - g.a0) * i / kArcSamples);
    s[i] = s[i - 1] + (p - prev).norm();
    prev = p;
  }
  return s;
}

// The point at fraction t of the arc's length; `s` is its CumulativeLength, needed only for a
// squashed arc (on the circle, equal angles are equal lengths).
Eigen::Vector3d PointAt(const Arc& arc, const ArcGeometry& g, const std::vector<double>& s,
                        double t) {
  if (g.k < 1e-12) return arc.grasp + t * (arc.release - arc.grasp);
  if (t >= 1.0) return arc.release;  // exact end point
  if (arc.height_scale == 1.0) return CirclePoint(arc, g, g.a0 + t * (g.a1 - g.a0));
  const double target = t * s.back();
  const int i = std::clamp(static_cast<int>(std::upper_bound(s.begin(), s.end(), target) -
                                            s.begin()) - 1, 0, kArcSamples - 1);
  const double w = s[i + 1] > s[i] ? (target - s[i]) / (s[i + 1] - s[i]) : 0.0;
  return CirclePoint(arc, g, g.a0 + (g.a1 - g.a0) * (i + w) / kArcSamples);
}

bool Squashed(const Arc& arc, const ArcGeometry& g) {
  return g.k >= 1e-12 && arc.height_scale != 1.0;
}
}  // namespace

double Arc::Length() const {
  ArcGeometry g = Geometry(*this);
  if (g.k < 1e-12) return std::abs(g.h);
  if (!Squashed(*this, g)) return g.c * (g.a0 - g.a1);
  return CumulativeLength(*this, g).back();
}

Eigen::Vector3d Arc::At(double t) const {
  ArcGeometry g = Geometry(*this);
  return PointAt(*this, g, Squashed(*this, g) ? CumulativeLength(*this, g) : std::vector<double>{},
                 t);
}

std::vector<Eigen::Vector3d> Arc::Divide(int segments) const {
  ArcGeometry g = Geometry(*this);
  const std::vector<double> s = Squashed(*this, g) ? CumulativeLength(*this, g)
                                                   : std::vector<double>{};
  std::vector<Eigen::Vector3d> points(segments + 1);
  for (int f = 0; f <= segments; ++f) {
    points[f] = PointAt(*this, g, s, static_cast<double>(f) / segments);
  }
  return points;
}

std::array<Eigen::Vector3d, 2> ReleasePoints(const Manipulation& m,
                                             const std::array<Eigen::Vector3d, 2>& g) {
  std::array<Eigen::Vector3d, 2> r = g;
  Eigen::Vector2d d_world = m.d / kNormScale;
  if (!m.dual()) {
    r[0].head<2>() = g[0].head<2>() + d_world;
  } else {
    double len = d_world.norm();
    if (len > 1e-12) {
      Eigen::Vector2d n = d_world / len;
      Eigen::Vector2d p = 0.5 * (g[0].head<2>() + g[1].head<2>() + d_world);
      for (int h = 0; h < 2; ++h) {
        Eigen::Vector2d q = g[h].head<2>();
        r[h].head<2>() = q + 2.0 * (p - q).dot(n) * n;  // mirror over m (through p, normal n)
      }
    }
  }
  for (int h = 0; h < m.hands(); ++h) {
    double k = (r[h] - g[h]).head<2>().norm();
    r[h].z() = g[h].z() + ReleaseLift(k);
  }
  return r;
}

Trajectory PlanTrajectory(const Manipulation& m, const Points& mesh, const ArcOptions& options) {
  options.Validate();
  CheckGridMesh(mesh, "manipulation start mesh");
  Trajectory t;
  t.hands = m.hands();
  t.settle_frames = options.settle_frames;
  std::array<Eigen::Vector3d, 2> grasp = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  t.grasp_vertex[0] = NearestVertex(m.g1.x(), m.g1.y());
  if (m.dual()) {
    t.grasp_vertex[1] = NearestVertex(m.g2.x(), m.g2.y());
    if (t.grasp_vertex[1] == t.grasp_vertex[0]) {
      throw InputError("manipulation: both grasp points map to the same vertex");
    }
  }
  for (int h = 0; h < t.hands; ++h) grasp[h] = mesh.row(t.grasp_vertex[h]).cast<double>();
  auto release = ReleasePoints(m, grasp);
  double longest = 0;
  for (int h = 0; h < t.hands; ++h) {
    t.arcs[h] = Arc{grasp[h], release[h], options.height_scale};
    longest = std::max(longest, t.arcs[h].Length());
  }
  t.motion_frames = std::max(
      options.min_frames,
      static_cast<int>(std::ceil(longest / (options.speed * options.frame_time) - 1e-9)));
  t.positions.resize(t.motion_frames + 1);
  for (int h = 0; h < 2; ++h) {
    const std::vector<Eigen::Vector3d> points =
        h < t.hands ? t.arcs[h].Divide(t.motion_frames)
                    : std::vector<Eigen::Vector3d>(t.motion_frames + 1,
                                                   Eigen::Vector3d::Constant(std::nan("")));
    for (int f = 0; f <= t.motion_frames; ++f) t.positions[f][h] = points[f];
  }
  t.motions.assign(t.TotalFrames(), {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  for (int f = 0; f < t.motion_frames; ++f) {
    for (int h = 0; h < t.hands; ++h) t.motions[f][h] = t.positions[f + 1][h] - t.positions[f][h];
  }
  return t;
}

}  // namespace refold::manip
