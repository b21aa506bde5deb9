#include "core/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/enum_names.h"
#include "core/error.h"
#include "core/normalize.h"
#include "core/symmetry.h"

namespace refold {
namespace {

void CheckSameShape(const Points& a, const Points& b) {
  if (a.rows() != b.rows() || a.rows() == 0) {
    throw InputError("metric: meshes have " + std::to_string(a.rows()) + " and " +
                     std::to_string(b.rows()) + " vertices");
  }
}

// Fills the triangles of a grid mesh into a raster of w x h cells with origin `lo`.
std::vector<uint8_t> RasterizeXy(const Points& m, Eigen::Vector2d lo, double pixel, int w, int h) {
  std::vector<uint8_t> img(static_cast<size_t>(w) * h, 0);
  for (const auto& f : GridFaces()) {
    Eigen::Vector2d p[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = (m.row(f[k]).head<2>().cast<double>().transpose() - lo) / pixel;
    }
    double area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
    int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x(), p[1].x(), p[2].x()}))));
    int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({p[0].x(), p[1].x(), p[2].x()}))));
    int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y(), p[1].y(), p[2].y()}))));
    int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({p[0].y(), p[1].y(), p[2].y()}))));
    if (std::abs(area) < 1e-12) continue;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        Eigen::Vector2d c(x + 0.5, y + 0.5);
        // barycentric sign test, orientation-independent
        double e[3];
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector2d& s = p[k];
          const Eigen::Vector2d& t = p[(k + 1) % 3];
          e[k] = ((t - s).x() * (c - s).y() - (t - s).y() * (c - s).x()) * (area > 0 ? 1 : -1);
        }
        if (e[0] >= 0 && e[1] >= 0 && e[2] >= 0) img[static_cast<size_t>(y) * w + x] = 1;
      }
    }
  }
  return img;
}

}  // namespace

double MeanVertexError(const Points& a, const Points& b, double side) {
  CheckSameShape(a, b);
  double sum = 0;
  for (int r = 0; r < a.rows(); ++r) sum += (a.row(r) - b.row(r)).cast<double>().norm();
  return sum / a.rows() / side;
}

double MinSymmetryVertexError(const Points& truth, const Points& estimate, int* best_symmetry,
                              double side) {
  CheckGridMesh(truth, "ground truth");
  CheckSameShape(truth, estimate);
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kSymmetries; ++k) {
    double e = MeanVertexError(ApplySymmetry(truth, k), estimate, side);
    if (e < best) {
      best = e;
      if (best_symmetry) *best_symmetry = k;
    }
  }
  return best;
}

double NormalizedMse(const Points& a, const Points& b) {
  CheckSameShape(a, b);
  double sum = 0;
  for (int r = 0; r < a.rows(); ++r) {
    sum += ((a.row(r) - b.row(r)).cast<double>() * kNormScale).squaredNorm();
  }
  return sum / (3.0 * a.rows());
}

namespace {
constexpr EnumNames<GoalFrame, 2> kGoalFrameNames = {
    {{GoalFrame::kWorld, "world"}, {GoalFrame::kCloth, "cloth"}}};
}  // namespace

GoalFrame ParseGoalFrame(const std::string& name) {
  return ParseEnum(kGoalFrameNames, name, "goal frame");
}

std::string ToString(GoalFrame frame) { return EnumName(kGoalFrameNames, frame); }

Points InGoalFrame(const Points& shape, const Points& goal, GoalFrame frame) {
  if (frame == GoalFrame::kWorld) return shape;
  CheckSameShape(shape, goal);
  const Eigen::Vector2d d = XyBoxCentre(goal) - XyBoxCentre(shape);
  Points moved = shape;
  moved.col(0).array() += static_cast<float>(d.x());
  moved.col(1).array() += static_cast<float>(d.y());
  return moved;
}

double XyArea(const Points& mesh, double pixel) {
  CheckGridMesh(mesh, "area shape");
  if (!(pixel > 0)) throw std::invalid_argument("XyArea: pixel must be > 0");
  const Eigen::Vector2d lo = mesh.leftCols<2>().colwise().minCoeff().cast<double>().transpose();
  const Eigen::Vector2d hi = mesh.leftCols<2>().colwise().maxCoeff().cast<double>().transpose();
  const int w = static_cast<int>(std::ceil((hi.x() - lo.x()) / pixel)) + 1;
  const int h = static_cast<int>(std::ceil((hi.y() - lo.y()) / pixel)) + 1;
  if (static_cast<double>(w) * h > 1e8) throw InputError("XyArea: shape too large to raster");
  const auto r = RasterizeXy(mesh, lo, pixel, w, h);
  return std::count(r.begin(), r.end(), 1) * pixel * pixel;
}

double XyIou(const Points& a, const Points& b, const IouOptions& options) {
  CheckGridMesh(a, "IoU shape a");
  CheckGridMesh(b, "IoU shape b");
  if (!(options.pixel > 0)) throw std::invalid_argument("IouOptions.pixel must be > 0");
  Eigen::Vector2d lo = a.leftCols<2>().colwise().minCoeff().cast<double>().transpose().cwiseMin(
      b.leftCols<2>().colwise().minCoeff().cast<double>().transpose());
  Eigen::Vector2d hi = a.leftCols<2>().colwise().maxCoeff().cast<double>().transpose().cwiseMax(
      b.leftCols<2>().colwise().maxCoeff().cast<double>().transpose());
  lo.array() -= 2 * options.pixel;
  hi.array() += 2 * options.pixel;
  int w = static_cast<int>(std::ceil((hi.x() - lo.x()) / options.pixel));
  int h = static_cast<int>(std::ceil((hi.y() - lo.y()) / options.pixel));
  if (static_cast<double>(w) * h > 1e8) throw InputError("IoU: shapes too far apart to raster");
  auto ra = RasterizeXy(a, lo, options.pixel, w, h);
  auto rb = RasterizeXy(b, lo, options.pixel, w, h);
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < ra.size(); ++i) {
    inter += ra[i] & rb[i];
    uni += ra[i] | rb[i];
  }
  return uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
}

}  // namespace refold
