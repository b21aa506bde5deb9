#pragma once
// PLY meshes and point clouds (ASCII and binary little-endian). Vertices are read from the
// x, y, z properties of the "vertex" element (float or double; other properties are skipped);
// faces from the "face" element's vertex_indices (or vertex_index) list.

#include <array>
#include <string>
#include <vector>

#include "core/grid.h"

namespace refold {

struct PlyData {
  Points vertices;                          ///< N x 3
  std::vector<std::array<int, 3>> faces;    ///< triangles (polygons are fanned on read)
};

enum class PlyFormat { kAscii, kBinaryLittleEndian };

/// Reads a PLY file; throws InputError naming the file and the problem (missing header fields,
/// truncated data, face indices out of range, unsupported formats).
PlyData ReadPly(const std::string& path);

/// Writes atomically. Vertices as float x y z; faces as uchar count + int indices.
void WritePly(const std::string& path, const PlyData& data,
              PlyFormat format = PlyFormat::kBinaryLittleEndian);

/// Reads a 32x32 grid mesh (world frame, meters); throws InputError if it is not one.
Points ReadGridMeshPly(const std::string& path);

/// Writes a 32x32 grid mesh with its faces.
void WriteGridMeshPly(const std::string& path, const Points& mesh,
                      PlyFormat format = PlyFormat::kBinaryLittleEndian);

/// Reads the vertices of any PLY (a point cloud); throws InputError on NaN.
Points ReadPointCloudPly(const std::string& path);

}  // namespace refold
