#pragma once
// The 32x32 cloth grid: vertex indexing, geodesic coordinates, the flat cloth, faces.
// Conventions (docs/conventions.md): vertex (i, j) has geodesic coordinates
// u = -1 + 2i/31, v = -1 + 2j/31 and is stored at index 32*i + j; the flat cloth lies at
// (side/2 * u, side/2 * v, 0) in the world frame, meters.

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

namespace refold {

constexpr int kGrid = 32;                  ///< vertices per side
constexpr int kVertices = kGrid * kGrid;   ///< 1024
constexpr double kClothSide = 0.24;        ///< default cloth side, meters
constexpr double kFrameTime = 0.04;        ///< seconds per frame
constexpr int kSettleFrames = 40;          ///< zero-motion frames after release

/// N x 3 float positions, row-major (row r = point r). Used for meshes (N = 1024) and clouds.
using Points = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

inline constexpr int VertexIndex(int i, int j) { return kGrid * i + j; }
inline constexpr int VertexRow(int index) { return index / kGrid; }
inline constexpr int VertexCol(int index) { return index % kGrid; }

/// Geodesic coordinate of grid index i (or j): -1 + 2i/31.
inline constexpr double GeodesicCoord(int i) { return -1.0 + 2.0 * i / (kGrid - 1); }

/// Geodesic (u, v) of a vertex index.
Eigen::Vector2d Geodesic(int index);

/// The index of the vertex whose geodesic coordinates are nearest to (u, v).
/// Throws InputError when u or v is not finite or outside [-1, 1].
int NearestVertex(double u, double v);

/// The row of `mesh` nearest to `p` (the first on ties), other than `except` (-1: none); -1 for
/// an empty mesh.
int NearestMeshVertex(const Points& mesh, const Eigen::Vector3d& p, int except = -1);

/// The flat cloth of the given side length, centred on the world origin at z = 0.
Points FlatCloth(double side = kClothSide);

/// Two triangles per grid cell, counter-clockwise seen from +z on the flat cloth.
const std::vector<std::array<int, 3>>& GridFaces();

/// Bound on a grid mesh's coordinates (meters, world frame; normalized frames are smaller): a
/// vertex beyond it is a unit or file error, and would make the simulator's spatial hash and the
/// renderers size their grids by it.
constexpr float kMaxMeshCoordinate = 10.0f;

/// Throws InputError naming `what` unless `mesh` has kVertices rows, only finite values, and
/// every coordinate within kMaxMeshCoordinate of 0.
void CheckGridMesh(const Points& mesh, const std::string& what);

/// Throws InputError naming `what` if any value is NaN or infinite.
void CheckFinite(const Points& points, const std::string& what);

}  // namespace refold
