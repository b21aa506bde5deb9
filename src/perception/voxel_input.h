#pragma once
// The VtM net's input from a world point cloud (docs/conventions.md): VtmFrame (translation by
// the centre of the XY bounding box, scale 1.4 / 0.24 per meter), then core Voxelize
// (tanh(3z) boost, z_b in [0, 1), x and y in [-1, 1); points outside dropped and counted).

#include "core/grid.h"
#include "core/normalize.h"
#include "core/voxel.h"

namespace refold {

struct VoxelInput {
  NormFrame frame;     ///< world <-> normalized; moves the estimate back to the world frame
  Points normalized;   ///< the input points in the normalized workspace
  VoxelGrid grid;      ///< grid.dropped counts the points outside the workspace
};

/// Throws InputError on an empty cloud or a NaN/infinite coordinate (naming the point).
VoxelInput MakeVoxelInput(const Points& world_points);

}  // namespace refold
