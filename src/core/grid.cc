#include "core/grid.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.h"

namespace refold {

Eigen::Vector2d Geodesic(int index) {
  return {GeodesicCoord(VertexRow(index)), GeodesicCoord(VertexCol(index))};
}

int NearestMeshVertex(const Points& mesh, const Eigen::Vector3d& p, int except) {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (int v = 0; v < mesh.rows(); ++v) {
    const double d = (mesh.row(v).cast<double>().transpose() - p).squaredNorm();
    if (d < best_d && v != except) best_d = d, best = v;
  }
  return best;
}

int NearestVertex(double u, double v) {
  if (!std::isfinite(u) || !std::isfinite(v) || std::abs(u) > 1.0 || std::abs(v) > 1.0) {
    std::ostringstream s;
    s << "geodesic point (" << u << ", " << v << ") is outside the cloth [-1, 1]^2";
    throw InputError(s.str());
  }
  auto to_index = [](double c) {
    int k = static_cast<int>(std::lround((c + 1.0) * 0.5 * (kGrid - 1)));
    return std::min(std::max(k, 0), kGrid - 1);
  };
  return VertexIndex(to_index(u), to_index(v));
}

Points FlatCloth(double side) {
  Points p(kVertices, 3);
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) {
      p.row(VertexIndex(i, j)) << static_cast<float>(0.5 * side * GeodesicCoord(i)),
          static_cast<float>(0.5 * side * GeodesicCoord(j)), 0.0f;
    }
  }
  return p;
}

const std::vector<std::array<int, 3>>& GridFaces() {
  static const std::vector<std::array<int, 3>> faces = [] {
    std::vector<std::array<int, 3>> f;
    f.reserve(2 * (kGrid - 1) * (kGrid - 1));
    for (int i = 0; i + 1 < kGrid; ++i) {
      for (int j = 0; j + 1 < kGrid; ++j) {
        int a = VertexIndex(i, j), b = VertexIndex(i + 1, j), c = VertexIndex(i + 1, j + 1),
            d = VertexIndex(i, j + 1);
        // u runs along x and v along y, so (a, b, c) is counter-clockwise from +z.
        f.push_back({a, b, c});
        f.push_back({a, c, d});
      }
    }
    return f;
  }();
  return faces;
}

void CheckFinite(const Points& points, const std::string& what) {
  for (int r = 0; r < points.rows(); ++r) {
    if (!points.row(r).allFinite()) {
      std::ostringstream s;
      s << what << ": point " << r << " is not finite (NaN or infinity)";
      throw InputError(s.str());
    }
  }
}

void CheckGridMesh(const Points& mesh, const std::string& what) {
  if (mesh.rows() != kVertices) {
    std::ostringstream s;
    s << what << ": expected a " << kGrid << "x" << kGrid << " grid mesh (" << kVertices
      << " vertices), got " << mesh.rows() << " vertices";
    throw InputError(s.str());
  }
  CheckFinite(mesh, what);
  for (int v = 0; v < kVertices; ++v) {
    const float r = mesh.row(v).cwiseAbs().maxCoeff();
    if (r > kMaxMeshCoordinate) {
      std::ostringstream s;
      s << what << ": vertex " << v << " has a coordinate of " << r << " m (a cloth on the table lies within "
        << kMaxMeshCoordinate << " m of the origin)";
      throw InputError(s.str());
    }
  }
}

}  // namespace refold
