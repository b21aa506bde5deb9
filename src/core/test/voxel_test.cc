#include "core/voxel.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

namespace refold {

// Brute force: test every voxel's box for containment of each point.
static VoxelGrid BruteForce(const Points& p) {
  VoxelGrid g;
  for (int r = 0; r < p.rows(); ++r) {
    double zb = std::tanh(3.0 * p(r, 2));
    bool placed = false;
    for (int x = 0; x < kVoxels && !placed; ++x) {
      double x0 = -1 + 2.0 * x / kVoxels, x1 = -1 + 2.0 * (x + 1) / kVoxels;
      if (!(p(r, 0) >= x0 && p(r, 0) < x1)) continue;
      for (int y = 0; y < kVoxels && !placed; ++y) {
        double y0 = -1 + 2.0 * y / kVoxels, y1 = -1 + 2.0 * (y + 1) / kVoxels;
        if (!(p(r, 1) >= y0 && p(r, 1) < y1)) continue;
        for (int z = 0; z < kVoxels && !placed; ++z) {
          if (zb >= static_cast<double>(z) / kVoxels && zb < (z + 1.0) / kVoxels) {
            g.data[VoxelGrid::Index(x, y, z)] = 1;
            placed = true;
          }
        }
      }
    }
    if (!placed) ++g.dropped;
  }
  return g;
}

TEST(Voxelize, EqualsBruteForceOnRandomPoints) {
  Rng rng(7);
  Points p(3000, 3);
  for (int r = 0; r < p.rows(); ++r) {
    // avoid exact bin edges where float/double rounding could differ
    p(r, 0) = static_cast<float>(rng.Uniform(-1.2, 1.2));
    p(r, 1) = static_cast<float>(rng.Uniform(-1.2, 1.2));
    p(r, 2) = static_cast<float>(rng.Uniform(-0.1, 1.5));
  }
  VoxelGrid fast = Voxelize(p), slow = BruteForce(p);
  EXPECT_EQ(fast.dropped, slow.dropped);
  int diff = 0;
  for (size_t i = 0; i < fast.data.size(); ++i) diff += fast.data[i] != slow.data[i];
  EXPECT_EQ(diff, 0);
  EXPECT_GT(fast.dropped, 0);
  EXPECT_GT(fast.Occupied(), 100);
}

TEST(Voxelize, BoostedZBinsAreFinestNearTheTable) {
  EXPECT_EQ(VoxelBinZ(0.0f), 0);
  EXPECT_EQ(VoxelBinZ(-0.01f), -1);  // below the table: dropped
  EXPECT_EQ(VoxelBinZ(0.0105f), 1);  // tanh(3*0.0105)*32 = 1.007
  EXPECT_EQ(VoxelBinZ(5.0f), 31);    // tanh saturates below 1: never clipped on top
  EXPECT_EQ(VoxelBinXY(-1.0f), 0);
  EXPECT_EQ(VoxelBinXY(1.0f), -1);
  EXPECT_EQ(VoxelBinXY(std::nanf("")), -1);
}

}  // namespace refold
