#pragma once
// Binary voxelization of normalized points (paper eq. 1; docs/conventions.md): x and y span
// [-1, 1) in 32 bins, z is boosted z_b = tanh(3z) and z_b spans [0, 1) in 32 bins.
// Storage is uint8 [x][y][z] in C order, 1 = at least one point in the voxel.

#include <cstdint>
#include <vector>

#include "core/grid.h"

namespace refold {

constexpr int kVoxels = 32;  ///< bins per axis

struct VoxelGrid {
  std::vector<uint8_t> data = std::vector<uint8_t>(kVoxels * kVoxels * kVoxels, 0);
  int dropped = 0;  ///< points that fell outside the workspace (or were not finite)

  static constexpr int Index(int x, int y, int z) { return (x * kVoxels + y) * kVoxels + z; }
  uint8_t at(int x, int y, int z) const { return data[Index(x, y, z)]; }
  int Occupied() const;
};

/// The voxel bin of one normalized coordinate on each axis, or -1 when outside.
int VoxelBinXY(float c);
int VoxelBinZ(float z);  ///< takes the raw z; boosts it with tanh(3z)

/// Voxelizes points given in the normalized workspace (already centred).
VoxelGrid Voxelize(const Points& normalized_points);

}  // namespace refold
