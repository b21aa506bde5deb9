#include "core/normalize.h"

#include "core/error.h"

namespace refold {

Points NormFrame::ToNormalized(const Points& world) const {
  Points n = world;
  n.col(0).array() -= static_cast<float>(centre.x());
  n.col(1).array() -= static_cast<float>(centre.y());
  n *= static_cast<float>(kNormScale);
  return n;
}

Points NormFrame::ToWorld(const Points& normalized) const {
  Points w = normalized / static_cast<float>(kNormScale);
  w.col(0).array() += static_cast<float>(centre.x());
  w.col(1).array() += static_cast<float>(centre.y());
  return w;
}

Eigen::Vector2d XyBoxCentre(const Points& points) {
  if (points.rows() == 0) throw InputError("cannot centre an empty point cloud");
  CheckFinite(points, "point cloud");
  Eigen::Vector2f lo = points.leftCols<2>().colwise().minCoeff();
  Eigen::Vector2f hi = points.leftCols<2>().colwise().maxCoeff();
  return (0.5f * (lo + hi)).cast<double>();
}

NormFrame VtmFrame(const Points& input_points) { return NormFrame{XyBoxCentre(input_points)}; }

NormFrame ManipulationFrame(const Points& first_frame_mesh) {
  return NormFrame{XyBoxCentre(first_frame_mesh)};
}

}  // namespace refold
