#include "manip/manipulation.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/normalize.h"
#include "core/test/expect_throws_message.h"

namespace refold::manip {

TEST(Manipulation, ParsesSixNumbersAndNanSecondGrasp) {
  Manipulation m = Manipulation::Parse("-1 -1 -1 1 1.4 0");
  EXPECT_TRUE(m.dual());
  EXPECT_DOUBLE_EQ(m.d.x(), 1.4);
  Manipulation s = Manipulation::Parse("1 1 nan nan -0.5 0.5");
  EXPECT_FALSE(s.dual());
  EXPECT_EQ(s.hands(), 1);
}

TEST(Manipulation, MalformedTextIsAnInputError) {
  EXPECT_THROWS_MESSAGE(Manipulation::Parse("1 2 3"), InputError,
                        "expected 6 numbers \"U1 V1 U2 V2 DX DY\" (U2 V2 may be nan), got 3");
  EXPECT_THROWS_MESSAGE(Manipulation::Parse("-1 -1 -1 1 x 0"), InputError,
                        "manipulation: 'x' is not a number");
  EXPECT_THROWS_MESSAGE(Manipulation::Parse("-1.5 -1 -1 1 1 0"), InputError,
                        "grasp point g1 (-1.5, -1) is outside the cloth's geodesic range");
  EXPECT_THROWS_MESSAGE(Manipulation::Parse("-1 -1 nan 1 1 0"), InputError,
                        "the second grasp point must be two numbers or 'nan nan'");
  EXPECT_THROWS_MESSAGE(Manipulation::Parse("-1 -1 -1 1 nan 0"), InputError,
                        "displacement (DX DY) must be finite");
}

TEST(Manipulation, HalfFoldReleasesOnTheOppositeCorners) {
  Trajectory t = PlanTrajectory(Manipulation::Parse("-1 -1 -1 1 1.4 0"), FlatCloth());
  ASSERT_EQ(t.hands, 2);
  EXPECT_EQ(t.grasp_vertex[0], VertexIndex(0, 0));
  EXPECT_EQ(t.grasp_vertex[1], VertexIndex(0, 31));
  Eigen::Vector3d r0 = t.arcs[0].release, r1 = t.arcs[1].release;
  EXPECT_NEAR(r0.x(), 0.12, 1e-6);
  EXPECT_NEAR(r0.y(), -0.12, 1e-6);
  EXPECT_NEAR(r1.x(), 0.12, 1e-6);
  EXPECT_NEAR(r1.y(), 0.12, 1e-6);
  // release height: min(0.2 normalized, k/2) with k = 0.24 m -> 0.2 / kNormScale
  EXPECT_NEAR(r0.z(), 0.2 / kNormScale, 1e-9);
  // last position is the release point, first the grasp point
  EXPECT_NEAR((t.positions.back()[0] - r0).norm(), 0, 1e-12);
  EXPECT_NEAR((t.positions.front()[1] - Eigen::Vector3d(-0.12, 0.12, 0)).norm(), 0, 1e-6);
}

// The hands' paths of a mirrored or turned fold on the flat cloth are the original's paths
// mirrored or turned: the geometry of the symmetry, exact up to rounding.
TEST(Manipulation, MirroredAndRotatedFoldsMoveTheHandsAlongTheTransformedPaths) {
  const Manipulation folds[] = {Manipulation::Parse("-1 -1 -1 1 1.4 0"),
                                Manipulation::Parse("0.3 -0.8 nan nan -0.5 0.9"),
                                Manipulation::Parse("-0.2 0.6 1 -0.4 0.7 -0.3")};
  for (const Manipulation& m : folds) {
    const Trajectory t = PlanTrajectory(m, FlatCloth());
    const Trajectory mirrored = PlanTrajectory(m.Mirrored(), FlatCloth());
    ASSERT_EQ(mirrored.positions.size(), t.positions.size()) << m.ToString();
    for (int h = 0; h < t.hands; ++h) {
      const int v = t.grasp_vertex[h];
      EXPECT_EQ(mirrored.grasp_vertex[h], VertexIndex(kGrid - 1 - VertexRow(v), VertexCol(v)))
          << m.ToString();
    }
    for (int q = -1; q <= 2; ++q) {
      const Trajectory turned = PlanTrajectory(m.Rotated(q), FlatCloth());
      ASSERT_EQ(turned.positions.size(), t.positions.size()) << m.ToString() << " q " << q;
      const double a = q * M_PI / 2;
      const Eigen::Matrix3d r = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      for (size_t f = 0; f < t.positions.size(); ++f) {
        for (int h = 0; h < t.hands; ++h) {
          EXPECT_LT((turned.positions[f][h] - r * t.positions[f][h]).norm(), 1e-9);
        }
      }
    }
    for (size_t f = 0; f < t.positions.size(); ++f) {
      for (int h = 0; h < t.hands; ++h) {
        const Eigen::Vector3d p = t.positions[f][h];
        EXPECT_LT((mirrored.positions[f][h] - Eigen::Vector3d(-p.x(), p.y(), p.z())).norm(), 1e-9)
            << m.ToString() << " frame " << f;
      }
    }
  }
  EXPECT_TRUE(std::isnan(Manipulation::Parse("1 1 nan nan 1 0").Rotated(1).g2.x()));
  EXPECT_EQ(folds[0].Rotated(4).ToArray(), folds[0].ToArray());
}

TEST(Manipulation, HalfFoldKeepsTheHandsDistanceConstant) {
  Trajectory t = PlanTrajectory(Manipulation::Parse("-1 -1 -1 1 1.4 0"), FlatCloth());
  for (const auto& p : t.positions) EXPECT_NEAR((p[0] - p[1]).norm(), 0.24, 1e-6);
}

TEST(Manipulation, PaperArcsLieOnTheirCircleAndRiseAboveTheGrasp) {
  ArcOptions paper;
  paper.height_scale = 1.0;
  Trajectory t = PlanTrajectory(Manipulation::Parse("1 1 nan nan -1.0 -0.6"), FlatCloth(), paper);
  const Arc& a = t.arcs[0];
  double k = (a.release - a.grasp).head<2>().norm(), h = a.release.z() - a.grasp.z();
  double c = (k * k + h * h) / (2 * k);
  Eigen::Vector2d dir = (a.release - a.grasp).head<2>() / k;
  Eigen::Vector3d centre = a.grasp;
  centre.head<2>() += c * dir;
  for (const auto& p : t.positions) {
    EXPECT_NEAR((p[0] - centre).norm(), c, 1e-9);
    EXPECT_GE(p[0].z(), a.grasp.z() - 1e-12);
  }
}

// The default arc: at every point, the height above the straight grasp-release line is
// height_scale times the paper circle's at the same horizontal distance, and the frames divide
// it evenly by length.
TEST(Manipulation, DefaultArcsAreThePaperCircleSquashedTowardsTheGraspReleaseLine) {
  ArcOptions o;
  ASSERT_EQ(o.height_scale, 0.8);
  Trajectory t = PlanTrajectory(Manipulation::Parse("1 1 nan nan -1.0 -0.6"), FlatCloth(), o);
  const Arc& a = t.arcs[0];
  double k = (a.release - a.grasp).head<2>().norm(), h = a.release.z() - a.grasp.z();
  double c = (k * k + h * h) / (2 * k);
  Eigen::Vector2d dir = (a.release - a.grasp).head<2>() / k;
  double top = 0;
  for (const auto& p : t.positions) {
    double x = (p[0] - a.grasp).head<2>().dot(dir);
    EXPECT_NEAR(((p[0] - a.grasp).head<2>() - x * dir).norm(), 0, 1e-9);  // vertical plane
    double circle = std::sqrt(std::max(0.0, c * c - (x - c) * (x - c)));
    double line = h * x / k;
    EXPECT_NEAR(p[0].z() - a.grasp.z() - line, 0.8 * (circle - line), 1e-9);
    top = std::max(top, p[0].z() - a.grasp.z());
  }
  EXPECT_GT(top, 0.7 * c);  // still an arc over the top, not a straight line
  const int n = t.motion_frames;
  for (int f = 0; f < n; ++f) {
    EXPECT_NEAR(t.motions[f][0].norm(), a.Length() / n, 1e-3 * a.Length() / n);
  }
  EXPECT_NEAR((t.positions.back()[0] - a.release).norm(), 0, 1e-12);
  // shorter than the circle, longer than the straight line
  ArcOptions paper;
  paper.height_scale = 1.0;
  double circle_length = PlanTrajectory(Manipulation::Parse("1 1 nan nan -1.0 -0.6"),
                                        FlatCloth(), paper).arcs[0].Length();
  EXPECT_LT(a.Length(), circle_length);
  EXPECT_GT(a.Length(), (a.release - a.grasp).norm());
}

TEST(Manipulation, InvalidArcHeightScaleIsRejected) {
  ArcOptions o;
  o.height_scale = 0;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "ArcOptions.height_scale must be in (0, 1]");
  o.height_scale = 1.5;
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "ArcOptions.height_scale must be in (0, 1]");
  o.height_scale = std::nan("");
  EXPECT_THROWS_MESSAGE(o.Validate(), std::invalid_argument,
                        "ArcOptions.height_scale must be in (0, 1]");
}

TEST(Manipulation, SingleHandedMovesOnlyHandZeroAndSettlesWithZeros) {
  Manipulation m = Manipulation::Parse("1 -1 nan nan -0.8 0.3");
  Trajectory t = PlanTrajectory(m, FlatCloth());
  EXPECT_EQ(t.hands, 1);
  EXPECT_EQ(t.grasp_vertex[1], -1);
  EXPECT_EQ(static_cast<int>(t.motions.size()), t.motion_frames + 40);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int f = 0; f < t.TotalFrames(); ++f) {
    EXPECT_EQ(t.motions[f][1], Eigen::Vector3d::Zero());
    if (f >= t.motion_frames) {
      EXPECT_EQ(t.motions[f][0], Eigen::Vector3d::Zero());
    }
    sum += t.motions[f][0];
  }
  // the motions add up to release - grasp; the XY part is d in meters
  EXPECT_NEAR((sum - (t.arcs[0].release - t.arcs[0].grasp)).norm(), 0, 1e-9);
  EXPECT_NEAR(sum.x(), -0.8 / kNormScale, 1e-9);
}

TEST(Manipulation, FrameCountFollowsTheSpeedOfTheLongerArc) {
  ArcOptions o;
  o.speed = 0.05;
  Trajectory t = PlanTrajectory(Manipulation::Parse("-1 -1 1 -1 0 1.4"), FlatCloth(), o);
  double longest = std::max(t.arcs[0].Length(), t.arcs[1].Length());
  EXPECT_EQ(t.motion_frames, static_cast<int>(std::ceil(longest / (0.05 * 0.04))));
  for (int f = 0; f < t.motion_frames; ++f) {
    EXPECT_LE(t.motions[f][0].norm(), 0.05 * 0.04 + 1e-9);
  }
}

}  // namespace refold::manip
