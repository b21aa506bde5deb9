#include "data/loader.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"
#include "data/store.h"
#include "data/test/synthetic.h"

namespace refold {
namespace testing {
void WriteSyntheticDataset(const std::string& dir, int n, int per_part);
}
namespace fs = std::filesystem;
namespace {

class LoaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("refold_loader_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    testing::WriteSyntheticDataset(dir_.string(), 6, 2);
    ds_ = std::make_shared<data::Dataset>(dir_.string());
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::shared_ptr<data::Dataset> ds_;
};

}  // namespace

TEST_F(LoaderTest, TrainingWindowsStartInsideOneManipulationAndEndAtItsLastFrame) {
  data::LoaderOptions o;
  o.split = "train";
  o.seed = 3;
  data::WindowLoader loader(ds_, o);
  std::vector<int> train = ds_->Split("train");
  for (int i = 0; i < 25; ++i) {
    data::WindowSample s = loader.Next();
    Sequence whole = ds_->ReadSequence(s.spec.sequence);
    auto span = whole.spans[s.spec.manipulation];
    EXPECT_TRUE(std::count(train.begin(), train.end(), s.spec.sequence));
    EXPECT_EQ(s.span, span);
    EXPECT_GE(s.spec.start, span[0]);
    EXPECT_LT(s.spec.start, span[1]);
    EXPECT_EQ(s.spec.start + s.spec.length, span[1]);  // ends at the manipulation's last frame
    ASSERT_EQ(s.targets.size(), static_cast<size_t>(s.spec.length) * kVertices * 3);
    ASSERT_EQ(s.motions.size(), static_cast<size_t>(s.spec.length) * 6);
    EXPECT_EQ(s.start_positions, whole.Frame(s.spec.start));
    EXPECT_EQ(0, std::memcmp(s.targets.data(),
                             whole.positions.data() + (s.spec.start + 1) * kVertices * 3,
                             s.targets.size() * sizeof(float)));
    EXPECT_EQ(0, std::memcmp(s.motions.data(), whole.motions.data() + s.spec.start * 6,
                             s.motions.size() * sizeof(float)));
    EXPECT_EQ(s.grasped[0], whole.grasped[2 * s.spec.start]);
  }
}

TEST_F(LoaderTest, EvaluationWindowsHaveTheHorizonOrTheWholeManipulation) {
  for (int horizon : {5, 50, 100000}) {
    for (const data::WindowSpec& w : data::EvaluationWindows(*ds_, "all", horizon, 7)) {
      auto span = ds_->Spans(w.sequence)[w.manipulation];
      int n = span[1] - span[0];
      if (n < horizon) {
        EXPECT_EQ(w.start, span[0]);
        EXPECT_EQ(w.length, n);
      } else {
        EXPECT_EQ(w.length, horizon);
        EXPECT_GE(w.start, span[0]);
        EXPECT_LE(w.start, span[0] + n - horizon);
      }
    }
  }
  EXPECT_EQ(data::EvaluationWindows(*ds_, "all", 5, 7, /*first_only=*/true).size(), 6u);
}

TEST_F(LoaderTest, SameSeedSameStreamForAnyThreadCount) {
  data::LoaderOptions a;
  a.split = "all";
  a.threads = 1;
  a.seed = 9;
  data::LoaderOptions b = a;
  b.threads = 3;
  b.prefetch = 2;
  data::FrameLoader la(ds_, a), lb(ds_, b);
  data::WindowLoader wa(ds_, a), wb(ds_, b);
  for (int i = 0; i < 30; ++i) {
    data::FrameSample x = la.Next(), y = lb.Next();
    EXPECT_EQ(x.sequence, y.sequence);
    EXPECT_EQ(x.frame, y.frame);
    EXPECT_EQ(x.positions, y.positions);
    data::WindowSample u = wa.Next(), v = wb.Next();
    EXPECT_EQ(u.spec.start, v.spec.start);
    EXPECT_EQ(u.targets, v.targets);
  }
}

TEST_F(LoaderTest, FramesCarryTheirGraspState) {
  data::LoaderOptions o;
  o.split = "all";
  data::FrameLoader loader(ds_, o);
  EXPECT_GT(loader.frames(), 0);
  for (int i = 0; i < 20; ++i) {
    data::FrameSample s = loader.Next();
    Sequence whole = ds_->ReadSequence(s.sequence);
    EXPECT_EQ(s.positions, whole.Frame(s.frame));
    EXPECT_EQ(s.grasped[0], whole.grasped[2 * s.frame]);
    EXPECT_EQ(s.grasped[1], whole.grasped[2 * s.frame + 1]);
    auto span = whole.spans[s.manipulation];
    EXPECT_GE(s.frame, span[0]);
    EXPECT_LE(s.frame, span[1]);
  }
}

TEST_F(LoaderTest, ABadSplitIsAnInputError) {
  data::LoaderOptions o;
  o.split = "nope";
  EXPECT_THROWS_MESSAGE(data::WindowLoader(ds_, o), InputError, "unknown split 'nope'");
}

}  // namespace refold
