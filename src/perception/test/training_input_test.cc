#include "perception/training_input.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include "core/error.h"
#include "perception/camera.h"
#include "perception/rgbd_render.h"
#include "perception/test/test_scenes.h"

namespace refold::perception {
namespace {

using testing::FlatScene;
using testing::HalfFoldedScene;
using testing::LiftedCornerScene;

const Eigen::Vector3d kCam(-0.6, 0.0, 0.6);

TrainingInputOptions Plain() {
  TrainingInputOptions o;
  o.camera_offset.setZero();
  o.noise_std = 0;
  o.mirror_probability = 0;
  o.rotation_max_deg = 0;
  o.tilt_max_deg = 0;
  o.z_shift_max = 0;
  o.duplicates = 1;
  return o;
}

TEST(Visibility, FlatClothIsVisible) {
  auto v = VisibleVertices(FlatScene().mesh, {}, kCam);
  int n = 0;
  for (auto x : v) n += x;
  EXPECT_EQ(n, kVertices);
}

TEST(Visibility, VertexUnderAFoldIsInvisible) {
  auto s = HalfFoldedScene();
  auto v = VisibleVertices(s.mesh, {}, kCam);
  EXPECT_EQ(v[VertexIndex(5, 10)], 0);   // bottom layer, under the folded half
  EXPECT_EQ(v[VertexIndex(10, 20)], 0);
  EXPECT_EQ(v[VertexIndex(26, 10)], 1);  // top layer
  EXPECT_EQ(v[VertexIndex(20, 25)], 1);
  int bottom = 0, top = 0;
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; j < kGrid; ++j) (i < 16 ? bottom : top) += v[VertexIndex(i, j)];
  }
  EXPECT_LT(bottom, 64);      // at most a couple of rows at the crease/edges
  EXPECT_GT(top, 16 * 32 - 16);
}

TEST(Visibility, VertexUnderAGripperIsInvisible) {
  auto s = LiftedCornerScene();
  const int corner = VertexIndex(0, 31);
  auto with = VisibleVertices(s.mesh, s.grippers, kCam);
  auto without = VisibleVertices(s.mesh, {}, kCam);
  EXPECT_EQ(with[corner], 0);
  EXPECT_EQ(without[corner], 1);
  int a = 0, b = 0;
  for (int v = 0; v < kVertices; ++v) {
    a += with[v];
    b += without[v];
    EXPECT_LE(with[v], without[v]);
  }
  EXPECT_LT(a, b - 20);  // the forearm hides a region beyond the gripper
  VisibilityOptions no_hands;
  no_hands.hand_occlusion = false;
  EXPECT_EQ(VisibleVertices(s.mesh, s.grippers, kCam, no_hands), without);
}

TEST(Visibility, AgreesWithTheRenderedMask) {
  // a visible vertex projects into the rendered cloth silhouette; an invisible one mostly not
  for (const auto& s : testing::AllScenes()) {
    Camera cam = DefaultCamera();
    RgbdOptions ro;
    ro.noise = false;
    RgbdFrame f = RenderRgbd(s.mesh, s.grippers, cam, ro);
    auto vis = VisibleVertices(s.mesh, s.grippers, cam.Centre());
    int agree = 0, total = 0;
    for (int v = 0; v < kVertices; ++v) {
      Eigen::Vector3d p = cam.Project(s.mesh.row(v).cast<double>().transpose());
      int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
      // visible: a cloth pixel next to the vertex's shows a surface within 2.5 mm of it;
      // invisible: the vertex's own pixel does not show the cloth within 1.5 mm of it
      auto seen = [&](int xx, int yy, double tol) {
        const double d = f.depth.at<uint16_t>(yy, xx) * cam.depth_unit;
        return f.cloth_mask.at<uint8_t>(yy, xx) && std::abs(d - p.z()) < tol;
      };
      bool near_seen = false;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) near_seen = near_seen || seen(x + dx, y + dy, 0.0025);
      }
      agree += vis[v] ? near_seen : !seen(x, y, 0.0015);
      ++total;
    }
    // the steep lifted flap makes the one-pixel check noisy near its silhouette
    EXPECT_GT(agree, 0.96 * total) << s.name << ": " << agree;
  }
}

TEST(TrainingInput, DeterministicBySeed) {
  auto s = LiftedCornerScene();
  TrainingInput a = SynthesizeTrainingInput(s.mesh, s.grippers, 42);
  TrainingInput b = SynthesizeTrainingInput(s.mesh, s.grippers, 42);
  TrainingInput c = SynthesizeTrainingInput(s.mesh, s.grippers, 43);
  EXPECT_EQ(a.voxels.data, b.voxels.data);
  EXPECT_EQ(a.target, b.target);
  EXPECT_EQ(a.input_points, b.input_points);
  EXPECT_NE(a.voxels.data, c.voxels.data);
  EXPECT_EQ(a.target.rows(), kVertices);
  EXPECT_EQ(a.input_points.rows(), a.visible_count * 4);
  EXPECT_GT(a.voxels.Occupied(), 50);
}

TEST(TrainingInput, PlainInputIsTheCentredVisibleVertices) {
  auto s = HalfFoldedScene();
  TrainingInput t = SynthesizeTrainingInput(s.mesh, {}, 1, Plain());
  EXPECT_EQ(t.target, t.frame.ToNormalized(s.mesh));
  int r = 0;
  for (int v = 0; v < kVertices; ++v) {
    if (!t.visible[v]) continue;
    EXPECT_EQ(t.input_points.row(r), t.target.row(v));
    ++r;
  }
  EXPECT_EQ(r, t.input_points.rows());
  // the input's XY box is centred
  Eigen::Vector2f lo = t.input_points.leftCols<2>().colwise().minCoeff();
  Eigen::Vector2f hi = t.input_points.leftCols<2>().colwise().maxCoeff();
  EXPECT_LT((lo + hi).norm(), 1e-5);
  // the folded cloth spans 0.7 normalized units in x
  EXPECT_NEAR(hi.x() - lo.x(), 0.7 - 1.4 / 31 / 2, 0.03);
}

// The flat cloth, normalized (side 1.4) and turned by `deg` about its centre.
Points TurnedFlatCloth(double deg) {
  Points flat = FlatCloth() * static_cast<float>(kNormScale);
  Eigen::RowVector3f c = flat.colwise().mean();
  c.z() = 0;
  return RotateZ(flat.rowwise() - c, deg * M_PI / 180.0);
}

TEST(CanonicalHeading, PutsASquareClothAxisAlignedAtEveryTurn) {
  for (int deg = 0; deg <= 90; deg += 5) {
    const Points turned = TurnedFlatCloth(deg + 0.3 * (deg % 3));
    const CanonicalHeading h = CanonicalHeading::Of(turned);
    EXPECT_GT(h.angle, -M_PI / 4 - 1e-9);
    EXPECT_LE(h.angle, M_PI / 4 + 1e-9);
    const Points c = h.Apply(turned);
    // axis-aligned: the box's half side is the cloth's (0.7), not a diamond's (0.99)
    EXPECT_NEAR(c.col(0).cwiseAbs().maxCoeff(), 0.7, 2e-3) << deg;
    EXPECT_NEAR(c.col(1).cwiseAbs().maxCoeff(), 0.7, 2e-3) << deg;
  }
}

TEST(CanonicalHeading, UndoInvertsApplyAndTurnsVariancesBack) {
  auto s = HalfFoldedScene();
  Points p = s.mesh * static_cast<float>(kNormScale);
  p.col(0).array() -= p.col(0).mean();
  p.col(1).array() -= p.col(1).mean();
  const CanonicalHeading h = CanonicalHeading::Of(p, 0.2);
  EXPECT_FALSE(h.IsIdentity());
  EXPECT_LT((h.Undo(h.Apply(p)) - p).cwiseAbs().maxCoeff(), 1e-5);
  // canonical frame: its XY box is centred
  const Points c = h.Apply(p);
  EXPECT_LT((c.leftCols<2>().colwise().minCoeff() + c.leftCols<2>().colwise().maxCoeff()).norm(), 1e-5);
  // variances (1, 0) along the canonical x turn into (cos^2, sin^2)
  Points v(1, 3);
  v << 1, 0, 2;
  const Points w = h.UndoVariances(v);
  EXPECT_NEAR(w(0, 0), std::pow(std::cos(h.angle), 2), 1e-6);
  EXPECT_NEAR(w(0, 1), std::pow(std::sin(h.angle), 2), 1e-6);
  EXPECT_NEAR(w(0, 2), 2, 1e-6);
  // a point or none: the identity
  EXPECT_TRUE(CanonicalHeading::Of(Points(0, 3)).IsIdentity());
}

TEST(TrainingInput, CanonicalHeadingTurnsInputAndTargetAlike) {
  auto s = HalfFoldedScene();
  TrainingInputOptions o = Plain();
  o.canonical_heading = true;
  o.heading_jitter_deg = 10;
  TrainingInput t = SynthesizeTrainingInput(s.mesh, {}, 3, o);
  EXPECT_FALSE(t.heading.IsIdentity());
  EXPECT_LT((t.heading.Undo(t.target) - t.frame.ToNormalized(s.mesh)).cwiseAbs().maxCoeff(), 1e-5);
  int r = 0;
  for (int v = 0; v < kVertices; ++v) {
    if (!t.visible[v]) continue;
    EXPECT_LT((t.input_points.row(r) - t.target.row(v)).norm(), 1e-5);
    ++r;
  }
  // the voxels are those of the turned points
  EXPECT_EQ(t.voxels.data, Voxelize(t.input_points).data);
  // without jitter the heading is the cloud's own: the same cloth turned gives the same
  // canonical points, up to the quarter turns that the labelings absorb
  o.heading_jitter_deg = 0;
  Points turned = s.mesh;
  const Eigen::RowVector3f c = turned.colwise().mean();
  turned = RotateZ(turned.rowwise() - c, 0.5);
  turned.rowwise() += c;
  TrainingInputOptions no_occlusion = o;
  no_occlusion.occlusion = false;
  TrainingInput b = SynthesizeTrainingInput(s.mesh, {}, 3, no_occlusion);
  TrainingInput d = SynthesizeTrainingInput(turned, {}, 3, no_occlusion);
  double best = 1e9;
  for (int k = 0; k < 4; ++k)
    best = std::min<double>(best, (RotateZ(d.input_points, k * M_PI / 2) - b.input_points)
                                      .cwiseAbs().maxCoeff());
  EXPECT_LT(best, 1e-4);
}

// The hints must say where the held vertex and the table origin are in the very frame the target
// is in, through mirroring, rotation, re-centring and the canonical heading alike.
TEST(TrainingInput, HintsFollowTheTargetThroughEveryAugmentation) {
  auto s = LiftedCornerScene();
  Points mesh = s.mesh;
  mesh.col(0).array() += 0.04f;  // off the table's origin
  mesh.col(1).array() -= 0.03f;
  const int held = 31;
  const Eigen::Vector3d gripper = mesh.row(held).cast<double>().transpose();
  const Eigen::Vector3d none = Eigen::Vector3d::Constant(NAN);
  TrainingInputOptions o;  // every augmentation on
  o.canonical_heading = true;
  int mirrored = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    TrainingInput t = SynthesizeTrainingInput(mesh, {none, gripper}, seed, o);
    mirrored += t.mirrored;
    const VtmHints h = t.Hints({-1, held});
    EXPECT_EQ(h[2], 0);  // hand 0 is free: all zero
    EXPECT_EQ(h[3], 0);
    EXPECT_EQ(h[8], 1);  // hand 1 holds vertex 31 = (i 0, j 31)
    EXPECT_LT((Eigen::Vector3f(h[9], h[10], h[11]) - t.target.row(held).transpose()).norm(), 1e-5)
        << "seed " << seed;
    EXPECT_FLOAT_EQ(h[12], -1);
    EXPECT_FLOAT_EQ(h[13], 1);
    // the origin: the world point (0, 0) mapped as the mesh was; its distance to the held
    // vertex's XY is that of the world, scaled to normalized units
    const double world = std::hypot(gripper.x(), gripper.y()) * kNormScale;
    EXPECT_NEAR((Eigen::Vector2f(h[0], h[1]) - t.target.row(held).head<2>().transpose()).norm(),
                world, 1e-4);
  }
  EXPECT_GT(mirrored, 0);
  EXPECT_LT(mirrored, 8);
}

TEST(TrainingInput, KeepFootprintKeepsTheTiltedPointsOnTheTable) {
  auto s = FlatScene();
  TrainingInputOptions o = Plain();
  o.tilt_max_deg = 5;
  int lost = 0, kept = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    o.keep_footprint = false;
    lost += SynthesizeTrainingInput(s.mesh, {}, seed, o).voxels.dropped;
    o.keep_footprint = true;
    TrainingInput t = SynthesizeTrainingInput(s.mesh, {}, seed, o);
    kept += t.voxels.dropped;
    EXPECT_GE(t.input_points.col(2).minCoeff(), 0.0f);
  }
  EXPECT_GT(lost, 100);  // through the origin, a tilted flat cloth loses points under the table
  EXPECT_EQ(kept, 0);
}

TEST(TrainingInput, MirroringTwiceIsIdentity) {
  auto s = LiftedCornerScene();
  Points t = FlatCloth() * 3.0f;
  EXPECT_EQ(MirrorX(MirrorX(s.mesh)), s.mesh);
  EXPECT_EQ(MirrorX(MirrorX(t)), t);
  EXPECT_NE(MirrorX(s.mesh), s.mesh);
  // mirroring input and target alike
  TrainingInputOptions o = Plain();
  TrainingInput plain = SynthesizeTrainingInput(s.mesh, s.grippers, 9, o);
  o.mirror_probability = 1;
  TrainingInput m = SynthesizeTrainingInput(s.mesh, s.grippers, 9, o);
  EXPECT_TRUE(m.mirrored);
  EXPECT_LT((m.target - MirrorX(plain.target)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((m.input_points - MirrorX(plain.input_points)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(TrainingInput, RotationTurnsInputAndTargetAlike) {
  auto s = LiftedCornerScene();
  TrainingInputOptions o = Plain();
  TrainingInput plain = SynthesizeTrainingInput(s.mesh, s.grippers, 5, o);
  o.rotation_max_deg = 180;
  TrainingInput r = SynthesizeTrainingInput(s.mesh, s.grippers, 5, o);
  ASSERT_GT(std::abs(r.rotation_deg), 1.0);
  // the same rigid motion maps plain -> rotated for input and target: compare pairwise distances
  // and z, and check that the rotated input is the rotated target's visible rows
  EXPECT_LT((r.target.col(2) - plain.target.col(2)).cwiseAbs().maxCoeff(), 1e-6);
  for (int k = 0; k < 50; ++k) {
    int a = (k * 37) % kVertices, b = (k * 91 + 5) % kVertices;
    EXPECT_NEAR((r.target.row(a) - r.target.row(b)).norm(),
                (plain.target.row(a) - plain.target.row(b)).norm(), 1e-5);
  }
  int row = 0;
  for (int v = 0; v < kVertices; ++v) {
    if (!r.visible[v]) continue;
    EXPECT_LT((r.input_points.row(row) - r.target.row(v)).norm(), 1e-6);
    ++row;
  }
  Points back = RotateZ(RotateZ(plain.target, 0.7), -0.7);
  EXPECT_LT((back - plain.target).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(TrainingInput, TiltAndZShiftLeaveTheTargetUntouched) {
  auto s = LiftedCornerScene();
  TrainingInputOptions o;  // every augmentation on
  o.tilt_max_deg = 0;
  o.z_shift_max = 0;
  TrainingInput none = SynthesizeTrainingInput(s.mesh, s.grippers, 77, o);
  o.tilt_max_deg = 5;
  o.z_shift_max = 0.02;
  TrainingInput aug = SynthesizeTrainingInput(s.mesh, s.grippers, 77, o);
  EXPECT_EQ(aug.target, none.target);
  EXPECT_NE(aug.input_points, none.input_points);
  EXPECT_LE(std::abs(aug.tilt_x_deg), 5.0);
  EXPECT_LE(std::abs(aug.tilt_y_deg), 5.0);
  EXPECT_GE(aug.z_shift, 0.0);
  EXPECT_LT(aug.z_shift, 0.02);
  // the input is the tilted, shifted version of the un-augmented input
  Eigen::Matrix3f r = (Eigen::AngleAxisd(aug.tilt_y_deg * M_PI / 180, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(aug.tilt_x_deg * M_PI / 180, Eigen::Vector3d::UnitX()))
                          .toRotationMatrix()
                          .cast<float>();
  Points expect = none.input_points * r.transpose();
  expect.col(2).array() += static_cast<float>(aug.z_shift);
  EXPECT_LT((aug.input_points - expect).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(TrainingInput, ZShiftOnlyRaisesTheInput) {
  auto s = FlatScene();
  TrainingInputOptions o = Plain();
  o.z_shift_max = 0.02;
  TrainingInput t = SynthesizeTrainingInput(s.mesh, {}, 3, o);
  EXPECT_GT(t.z_shift, 0.0);
  for (int r = 0; r < t.input_points.rows(); ++r) {
    EXPECT_NEAR(t.input_points(r, 2), t.z_shift, 1e-6);
  }
  EXPECT_EQ(t.target.col(2).cwiseAbs().maxCoeff(), 0.0f);
}

TEST(TrainingInput, NoiseHasTheGivenStd) {
  auto s = FlatScene();
  TrainingInputOptions o = Plain();
  TrainingInput clean = SynthesizeTrainingInput(s.mesh, {}, 8, o);
  o.noise_std = 0.01;
  o.duplicates = 4;
  TrainingInput noisy = SynthesizeTrainingInput(s.mesh, {}, 8, o);
  ASSERT_EQ(noisy.input_points.rows(), 4 * clean.input_points.rows());
  double s2 = 0;
  int n = 0;
  for (int r = 0; r < noisy.input_points.rows(); ++r) {
    Eigen::RowVector3f d = noisy.input_points.row(r) - clean.input_points.row(r / 4);
    s2 += d.squaredNorm();
    n += 3;
  }
  EXPECT_NEAR(std::sqrt(s2 / n), 0.01, 0.0005);
  EXPECT_EQ(noisy.target, clean.target);
  // noise pushes about half the flat cloth's points below z = 0: they are dropped and counted
  EXPECT_GT(noisy.voxels.dropped, noisy.input_points.rows() / 3);
}

TEST(TrainingInput, CameraOffsetChangesOcclusionWithinBounds) {
  auto s = HalfFoldedScene();
  TrainingInputOptions o;
  int differ = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    TrainingInput t = SynthesizeTrainingInput(s.mesh, {}, seed, o);
    Eigen::Vector3d d = (t.camera_centre - o.camera_position).cwiseAbs();
    EXPECT_TRUE((d.array() <= o.camera_offset.array() + 1e-12).all());
    differ += t.visible != VisibleVertices(s.mesh, {}, o.camera_position);
  }
  EXPECT_GT(differ, 0);
}

TEST(TrainingInput, BadInput) {
  Points bad = FlatCloth();
  bad(3, 1) = NAN;
  EXPECT_THROWS_MESSAGE(SynthesizeTrainingInput(bad, {}, 0), InputError,
                        "mesh: point 3 is not finite");
  EXPECT_THROWS_MESSAGE(SynthesizeTrainingInput(Points(10, 3), {}, 0), InputError,
                        "expected a 32x32 grid mesh (1024 vertices), got 10 vertices");
  TrainingInputOptions o;
  o.duplicates = 0;
  EXPECT_THROWS_MESSAGE(SynthesizeTrainingInput(FlatCloth(), {}, 0, o), std::invalid_argument,
                        "TrainingInputOptions.duplicates must be in [1, 64]");
}

}  // namespace
}  // namespace refold::perception
