#include "perception/voxel_input.h"

#include "core/error.h"

namespace refold {

VoxelInput MakeVoxelInput(const Points& world_points) {
  if (world_points.rows() == 0) throw InputError("point cloud has no points");
  CheckFinite(world_points, "point cloud");
  VoxelInput v;
  v.frame = VtmFrame(world_points);
  v.normalized = v.frame.ToNormalized(world_points);
  v.grid = Voxelize(v.normalized);
  return v;
}

}  // namespace refold
