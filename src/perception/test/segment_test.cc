#include "perception/segment.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "perception/rgbd_render.h"
#include "perception/test/test_scenes.h"
#include "perception/voxel_input.h"

namespace refold::perception {
namespace {

using testing::AllScenes;
using testing::TestScene;

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Ericson, Real-Time Collision Detection, closest point on triangle
  Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  Eigen::Vector3d bp = p - b;
  double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  Eigen::Vector3d cp = p - c;
  double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  }
  double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

double DistanceToMesh(const Eigen::Vector3d& p, const Points& mesh) {
  double best = 1e9;
  for (const auto& f : GridFaces()) {
    Eigen::Vector3d a = mesh.row(f[0]).cast<double>(), b = mesh.row(f[1]).cast<double>(),
                    c = mesh.row(f[2]).cast<double>();
    // cheap reject
    if ((p - a).norm() > best + 0.02) continue;
    best = std::min(best, PointTriangleDistance(p, a, b, c));
  }
  return best;
}

// The previous frame's mask as tracking sees it when the cloth has moved a little: the true
// mask shifted by (6, -4) px.
cv::Mat ShiftedMask(const cv::Mat& mask) {
  cv::Mat shifted;
  cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 6, 0, 1, -4);
  cv::warpAffine(mask, shifted, shift, mask.size(), cv::INTER_NEAREST);
  return shifted;
}

class SegmentScenes : public ::testing::TestWithParam<int> {};

TEST_P(SegmentScenes, MaskMatchesTrueSilhouette) {
  const TestScene s = AllScenes()[GetParam()];
  Camera cam = DefaultCamera();
  RgbdOptions ro;
  ro.seed = 11;
  RgbdFrame f = RenderRgbd(s.mesh, s.grippers, cam, ro);
  SegmentInfo info;
  // first frame: colour + depth prior; the robot knows where its grippers are
  cv::Mat cold = SegmentCloth(f.color, f.depth, cam, SegmentOptions{}, cv::Mat(), s.grippers, &info);
  EXPECT_FALSE(info.tracked);
  EXPECT_GE(MaskIoU(cold, f.cloth_mask), 0.95) << s.name;
  // tracking from the previous mask, with the gripper positions
  cv::Mat tracked = SegmentCloth(f.color, f.depth, cam, SegmentOptions{}, cold, s.grippers, &info);
  EXPECT_TRUE(info.tracked);
  EXPECT_EQ(info.iterations, 1);
  EXPECT_GE(MaskIoU(tracked, f.cloth_mask), 0.95) << s.name;
  // tracking from a shifted previous mask (the cloth moved a little)
  cv::Mat moved =
      SegmentCloth(f.color, f.depth, cam, SegmentOptions{}, ShiftedMask(f.cloth_mask), s.grippers);
  EXPECT_GE(MaskIoU(moved, f.cloth_mask), 0.95) << s.name;
  // full-resolution GrabCut is at least as good
  SegmentOptions full;
  full.grabcut_scale = 1.0;
  cv::Mat fm = SegmentCloth(f.color, f.depth, cam, full, cold, s.grippers);
  EXPECT_GE(MaskIoU(fm, f.cloth_mask), 0.95) << s.name;
}

TEST_P(SegmentScenes, NoiseFreePointsLieOnTheMesh) {
  const TestScene s = AllScenes()[GetParam()];
  Camera cam = DefaultCamera();
  RgbdOptions ro;
  ro.noise = false;
  RgbdFrame f = RenderRgbd(s.mesh, s.grippers, cam, ro);
  cv::Mat mask = SegmentCloth(f.color, f.depth, cam, SegmentOptions{}, cv::Mat(), s.grippers);
  ASSERT_GE(MaskIoU(mask, f.cloth_mask), 0.95) << s.name;
  Points pts = BackProjectMask(f.depth, mask, cam, BackProjectOptions{}, s.grippers);
  ASSERT_GT(pts.rows(), 3000) << s.name;
  double worst = 0;
  for (int r = 0; r < pts.rows(); ++r) {
    worst = std::max(worst, DistanceToMesh(pts.row(r).cast<double>().transpose(), s.mesh));
  }
  EXPECT_LT(worst, 0.003) << s.name;
  VoxelInput v = MakeVoxelInput(pts);
  EXPECT_GT(v.grid.Occupied(), 100);
}

INSTANTIATE_TEST_SUITE_P(Perception, SegmentScenes, ::testing::Values(0, 1, 2));

TEST(Segment, MaskDoesNotDependOnOpenCVsRandomState) {
  // GrabCut's k-means draws from cv::theRNG(): the mask must not depend on what drew before
  Camera cam = DefaultCamera();
  int differing_runs = 0;
  for (const TestScene& s : AllScenes()) {
    for (uint64_t noise : {11, 12, 13}) {
      RgbdOptions ro;
      ro.seed = noise;
      RgbdFrame f = RenderRgbd(s.mesh, s.grippers, cam, ro);
      const cv::Mat shifted = ShiftedMask(f.cloth_mask);
      SegmentOptions full;
      full.grabcut_scale = 1.0;
      // cold start, tracking from a shifted mask, at full resolution
      for (int variant = 0; variant < 3; ++variant) {
        auto segment = [&] {
          return SegmentCloth(f.color, f.depth, cam, variant == 2 ? full : SegmentOptions{},
                              variant == 0 ? cv::Mat() : shifted, s.grippers);
        };
        cv::theRNG() = cv::RNG(1);
        cv::Mat a = segment();
        for (uint64_t state : {2ull, 12345ull, 987654321ull}) {
          cv::theRNG() = cv::RNG(state);
          if (cv::countNonZero(a != segment()) > 0) ++differing_runs;
        }
      }
    }
  }
  EXPECT_EQ(differing_runs, 0);
}

// The flat cloth and a half fold, turned 0, 30 and 60 degrees, moved over the table the camera
// sees (centres x from -0.26 to 0.38 m, y within +-0.34 m, the cloth whole on the table): a
// first frame's mask matches the renderer's everywhere, also where a fold leaves the cloth far
// off the table's centre (`-1 1 nan nan -1.26 1.27` puts it at x -0.34..-0.10, y 0.10..0.34).
TEST(Segment, FindsTheClothWhereverItLiesOnTheTable) {
  Camera cam = DefaultCamera();
  const Points flat = FlatCloth();
  Points half = flat;  // the far half laid onto the near one, 3 mm above it
  for (int v = 0; v < kVertices; ++v) {
    if (half(v, 0) > 0) {
      half(v, 0) = -half(v, 0);
      half(v, 2) = 0.003f;
    }
  }
  double worst = 1;
  std::string where;
  int placements = 0;
  for (const Points* shape : {&flat, static_cast<const Points*>(&half)}) {
    for (double deg : {0.0, 30.0, 60.0}) {
      const Eigen::Matrix3f r =
          Eigen::AngleAxisf(static_cast<float>(deg * M_PI / 180), Eigen::Vector3f::UnitZ()).toRotationMatrix();
      for (double x = -0.26; x <= 0.381; x += 0.16) {
        for (double y = -0.34; y <= 0.341; y += 0.17) {
          Points mesh = (*shape * r.transpose()).eval();
          mesh.col(0).array() += static_cast<float>(x);
          mesh.col(1).array() += static_cast<float>(y);
          // on the table (x from -0.40 to 0.50 m) and in view (the image's lower edge sees
          // the table's near edge within |y| <= 0.4 m)
          const Eigen::Vector3f lo = mesh.colwise().minCoeff(), hi = mesh.colwise().maxCoeff();
          if (lo.x() < -0.39f || hi.x() > 0.49f || std::max(-lo.y(), hi.y()) > 0.45f) continue;
          ++placements;
          RgbdOptions ro;
          ro.seed = 7;
          const RgbdFrame f = RenderRgbd(mesh, {}, cam, ro);
          const double iou = MaskIoU(SegmentCloth(f.color, f.depth, cam, SegmentOptions{}, cv::Mat(), {}),
                                     f.cloth_mask);
          if (iou < worst) {
            worst = iou;
            where = (shape == &flat ? "flat" : "half fold") + std::string(" at ") + std::to_string(x) +
                    ", " + std::to_string(y) + ", " + std::to_string(deg) + " deg";
          }
        }
      }
    }
  }
  EXPECT_GE(worst, 0.95) << where;
  EXPECT_GE(placements, 60);
}

// A previous mask from another place (a lost track, or frames of unrelated scenes through one
// estimator) finds nothing there; the frame is then searched afresh.
TEST(Segment, ALostTrackIsSearchedAfresh) {
  Camera cam = DefaultCamera();
  Points here = FlatCloth(), there = FlatCloth();
  here.col(0).array() -= 0.2f;
  there.col(0).array() += 0.25f;
  RgbdOptions ro;
  ro.seed = 7;
  const RgbdFrame a = RenderRgbd(here, {}, cam, ro), b = RenderRgbd(there, {}, cam, ro);
  SegmentInfo info;
  const cv::Mat mask =
      SegmentCloth(b.color, b.depth, cam, SegmentOptions{}, a.cloth_mask, {}, &info);
  EXPECT_TRUE(info.retracked);
  EXPECT_GE(MaskIoU(mask, b.cloth_mask), 0.95);
  // a track that still finds the cloth is not searched afresh
  SegmentInfo kept;
  SegmentCloth(b.color, b.depth, cam, SegmentOptions{}, b.cloth_mask, {}, &kept);
  EXPECT_TRUE(kept.tracked);
  EXPECT_FALSE(kept.retracked);
}

TEST(Segment, HandIsExcluded) {
  auto s = testing::LiftedCornerScene();
  Camera cam = DefaultCamera();
  RgbdFrame f = RenderRgbd(s.mesh, s.grippers, cam, RgbdOptions{});
  cv::Mat hand = (f.material == static_cast<int>(SceneMaterial::kGripper)) |
                 (f.material == static_cast<int>(SceneMaterial::kArm));
  // with the gripper positions, neither gripper nor forearm enters the mask
  cv::Mat mask = SegmentCloth(f.color, f.depth, cam, SegmentOptions{}, cv::Mat(), s.grippers);
  EXPECT_LT(cv::countNonZero(mask & hand), 0.01 * cv::countNonZero(hand));
  Points pts = BackProjectMask(f.depth, mask, cam, BackProjectOptions{}, s.grippers);
  for (int r = 0; r < pts.rows(); ++r) {
    EXPECT_FALSE(InsideHand(pts.row(r).cast<double>().transpose(), s.grippers[0], ArmGeometry{},
                            0.005));
  }
  // without them, the height limit still removes the forearm above max_cloth_height
  cv::Mat blind = SegmentCloth(f.color, f.depth, cam, SegmentOptions{}, cv::Mat(), {});
  cv::Mat arm = f.material == static_cast<int>(SceneMaterial::kArm);
  Points bp = BackProjectMask(f.depth, blind, cam, BackProjectOptions{}, {});
  for (int r = 0; r < bp.rows(); ++r) EXPECT_LE(bp(r, 2), 0.2);
  EXPECT_LT(cv::countNonZero(blind & arm), 0.5 * cv::countNonZero(arm));
}

TEST(Segment, BadInputNamesTheProblem) {
  Camera cam = DefaultCamera();
  cv::Mat color(576, 640, CV_8UC3, cv::Scalar(0, 0, 0)), depth(576, 640, CV_16UC1, cv::Scalar(0));
  cv::Mat small(288, 320, CV_16UC1, cv::Scalar(0));
  try {
    CheckRgbd(color, small, cam, "c.png", "d.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("differ in size"), std::string::npos) << e.what();
  }
  cv::Mat eight(576, 640, CV_8UC1, cv::Scalar(0));
  try {
    CheckRgbd(color, eight, cam, "c.png", "d.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("d.png: depth image must be 16-bit"), std::string::npos)
        << e.what();
  }
  // a scene with no cloth gives an empty mask, not an error
  cv::Mat m = SegmentCloth(color, depth, cam);
  EXPECT_EQ(cv::countNonZero(m), 0);
  EXPECT_THROWS_MESSAGE(MakeVoxelInput(Points(0, 3)), InputError, "point cloud has no points");
  Points nan(2, 3);
  nan << 0, 0, 0, NAN, 0, 0;
  EXPECT_THROWS_MESSAGE(MakeVoxelInput(nan), InputError, "point cloud: point 1 is not finite");
}

}  // namespace
}  // namespace refold::perception

namespace refold::perception {
namespace {

TEST(BackProject, LeavesTheMaskUntouched) {
  Camera cam = DefaultCamera();
  RgbdFrame f = RenderRgbd(FlatCloth(), {}, cam);
  cv::Mat mask = f.cloth_mask.clone();
  Points a = BackProjectMask(f.depth, mask, cam);
  Points b = BackProjectMask(f.depth, mask, cam);
  EXPECT_EQ(cv::countNonZero(mask != f.cloth_mask), 0);
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_GT(a.rows(), 5000);
}

}  // namespace
}  // namespace refold::perception
