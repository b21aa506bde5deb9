#include "core/normalize.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include "core/error.h"

namespace refold {

TEST(Normalize, FlatClothSpansPlusMinusPointSeven) {
  Points n = VtmFrame(FlatCloth()).ToNormalized(FlatCloth());
  EXPECT_NEAR(n.col(0).minCoeff(), -0.7, 1e-6);
  EXPECT_NEAR(n.col(0).maxCoeff(), 0.7, 1e-6);
  EXPECT_NEAR(n.col(1).maxCoeff(), 0.7, 1e-6);
}

TEST(Normalize, WorldNormalizedRoundTrip) {
  Points w = Points::Random(500, 3) * 0.3f;
  w.col(0).array() += 0.4f;
  NormFrame f = VtmFrame(w);
  Points back = f.ToWorld(f.ToNormalized(w));
  EXPECT_LT((back - w).cwiseAbs().maxCoeff(), 1e-6);
  // centring: the bounding box of the XY projection is centred on the origin
  Points n = f.ToNormalized(w);
  EXPECT_NEAR(n.col(0).minCoeff() + n.col(0).maxCoeff(), 0, 1e-5);
  EXPECT_NEAR(n.col(1).minCoeff() + n.col(1).maxCoeff(), 0, 1e-5);
  // z is only scaled
  EXPECT_NEAR(n(3, 2), w(3, 2) * kNormScale, 1e-5);
}

TEST(Normalize, VectorsOnlyScale) {
  Eigen::Vector3d v(0.24, 0, 0.01);
  EXPECT_NEAR(NormFrame::VectorToNormalized(v).x(), 1.4, 1e-12);
  EXPECT_NEAR(NormFrame::VectorToWorld(NormFrame::VectorToNormalized(v)).z(), 0.01, 1e-12);
}

TEST(Normalize, EmptyCloudIsAnError) { EXPECT_THROWS_MESSAGE(XyBoxCentre(Points(0, 3)), InputError, "cannot centre an empty point cloud"); }

}  // namespace refold
