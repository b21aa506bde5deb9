#include "core/voxel.h"

#include <cmath>

namespace refold {

int VoxelGrid::Occupied() const {
  int n = 0;
  for (uint8_t v : data) n += v;
  return n;
}

int VoxelBinXY(float c) {
  if (!(c >= -1.0f && c < 1.0f)) return -1;  // also rejects NaN
  int b = static_cast<int>(std::floor((c + 1.0f) * 0.5f * kVoxels));
  return b < kVoxels ? b : kVoxels - 1;
}

int VoxelBinZ(float z) {
  if (!(z >= 0.0f) || !std::isfinite(z)) return -1;
  // tanh(3z) < 1 for every finite z, but rounds to 1 for large z: clamp into the top bin.
  double zb = std::tanh(3.0 * static_cast<double>(z));
  int b = static_cast<int>(std::floor(zb * kVoxels));
  return b < kVoxels ? b : kVoxels - 1;
}

VoxelGrid Voxelize(const Points& p) {
  VoxelGrid g;
  for (int r = 0; r < p.rows(); ++r) {
    int x = VoxelBinXY(p(r, 0)), y = VoxelBinXY(p(r, 1)), z = VoxelBinZ(p(r, 2));
    if (x < 0 || y < 0 || z < 0) {
      ++g.dropped;
      continue;
    }
    g.data[VoxelGrid::Index(x, y, z)] = 1;
  }
  return g;
}

}  // namespace refold
