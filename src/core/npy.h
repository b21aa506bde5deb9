#pragma once
// NumPy .npy files (format 1.0/2.0, C order) for uint8 and float32 arrays. Voxel grids are
// uint8 [32][32][32] indexed [x][y][z].

#include <cstdint>
#include <string>
#include <vector>

#include "core/voxel.h"

namespace refold {

struct NpyArray {
  std::string dtype;            ///< "|u1" or "<f4"
  std::vector<size_t> shape;
  std::vector<uint8_t> bytes;   ///< raw little-endian data, C order
  size_t Count() const;
};

/// Reads uint8 or float32 arrays; throws InputError naming the file on anything else
/// (Fortran order, big endian, other dtypes, truncated data).
NpyArray ReadNpy(const std::string& path);
void WriteNpy(const std::string& path, const NpyArray& array);

/// Voxel grid helpers: shape [32][32][32] uint8 (values 0 or 1).
void WriteVoxelsNpy(const std::string& path, const VoxelGrid& grid);
VoxelGrid ReadVoxelsNpy(const std::string& path);

}  // namespace refold
