#include "data/generate.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/normalize.h"
#include "core/test/expect_throws_message.h"
#include "data/sequence_io.h"
#include "data/store.h"

namespace refold::data {
namespace fs = std::filesystem;
namespace {

fs::path TempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("refold_gen_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

// Small and fast: one manipulation per sequence, fast grippers, few substeps.
GenerateOptions Tiny(int sequences = 3) {
  GenerateOptions o;
  o.sequences = sequences;
  o.seed = 11;
  o.manipulations_per_sequence = 1;
  o.speed = 0.6;
  o.sequences_per_part = 1;
  o.sim.substeps = 4;
  o.deflate = 1;
  return o;
}

std::string DirBytes(const fs::path& dir) {
  std::string all;
  std::set<std::string> names;
  for (auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  for (const auto& n : names) all += n + ":" + ReadFileBytes((dir / n).string()) + "|";
  return all;
}

}  // namespace

TEST(DrawManipulation, HandRatioAndDisplacementBoundOverManyDraws) {
  GenerateOptions o;
  Rng rng(3, 0);
  int single = 0, dual = 0;
  double longest = 0, shortest = 1e9;
  Points flat = FlatCloth();
  std::set<int> corner_vertices = {0, 31, 992, 1023};
  for (int s = 0; s < 200; ++s) {  // 200 sequences x 3 = 600 manipulations
    for (int hands : DrawHandCounts(3, &rng)) {
      manip::Manipulation m;
      std::array<int, 2> v;
      ASSERT_TRUE(DrawManipulation(flat, hands, o, &rng, &m, &v));
      EXPECT_EQ(m.hands(), hands);
      (hands == 1 ? single : dual)++;
      longest = std::max(longest, m.d.norm());
      shortest = std::min(shortest, m.d.norm());
      EXPECT_TRUE(corner_vertices.count(v[0]));
      if (hands == 2) {
        EXPECT_TRUE(corner_vertices.count(v[1]));
        EXPECT_NE(v[0], v[1]);
      }
      EXPECT_EQ(NearestVertex(m.g1.x(), m.g1.y()), v[0]);
    }
  }
  EXPECT_EQ(dual, 2 * single);
  EXPECT_LE(longest, 2.0);
  EXPECT_GT(longest, 1.9);
  EXPECT_GE(shortest, o.min_displacement);
}

TEST(DrawHandCounts, OneManipulationSetsAreOneToTwoOnAverage) {
  Rng rng(5, 0);
  int dual = 0;
  for (int s = 0; s < 900; ++s) dual += DrawHandCounts(1, &rng)[0] == 2;
  EXPECT_NEAR(dual / 900.0, 2.0 / 3.0, 0.05);
}

TEST(GenerateSequence, FramesFollowTheLayoutAndGraspsAreConvexCorners) {
  GenerateOptions o = Tiny();
  o.manipulations_per_sequence = 3;
  sim::Model model = GenerationModel(o);
  GeneratedSequence g = GenerateSequence(model, o, 0);
  const Sequence& s = g.sequence;
  ASSERT_EQ(s.manipulation_count(), 3);
  for (const auto& p : ValidateSequence(s)) ADD_FAILURE() << p;
  EXPECT_EQ(g.stats.single_handed + g.stats.dual_handed, 3);
  EXPECT_EQ(g.stats.dual_handed, 2);
  for (int k = 0; k < 3; ++k) {
    auto [first, last] = s.spans[k];
    int mf = last - first - kSettleFrames;
    // motions[f] = hands[f+1] - hands[f] while moving, zero in the release and settle frames
    for (int f = first; f < last; ++f) {
      for (int h = 0; h < 2; ++h) {
        for (int i = 0; i < 3; ++i) {
          float m = s.motions[(f * 2 + h) * 3 + i];
          if (f >= first + mf || s.grasped[f * 2 + h] < 0) {
            EXPECT_EQ(m, 0.0f) << "frame " << f;
          } else {
            EXPECT_NEAR(m, s.hands[((f + 1) * 2 + h) * 3 + i] - s.hands[(f * 2 + h) * 3 + i],
                        1e-6);
          }
        }
      }
    }
    // each grasp lies on a convex corner of the silhouette it was drawn from (frame `first`)
    Points mesh = s.Frame(first);
    Silhouette sil = RasterizeSilhouette(mesh, o.corners.pixel);
    std::vector<Corner> corners = ConvexCorners(mesh, o.corners);
    for (int h = 0; h < 2; ++h) {
      int v = s.grasped[first * 2 + h];
      if (v < 0) continue;
      bool found = false;
      for (const Corner& c : corners) {
        if (c.vertex != v) continue;
        found = true;
        EXPECT_LT(sil.FillFraction(c.xy, o.corners.convex_radius), o.corners.max_fill);
        EXPECT_LT(sil.BoundaryDistance(c.xy), 1.5 * o.corners.pixel);
      }
      EXPECT_TRUE(found) << "manipulation " << k << " hand " << h << " vertex " << v;
      // the grasped vertex is near that corner in XY (the topmost vertex there)
      Eigen::Vector2d xy(mesh(v, 0), mesh(v, 1));
      EXPECT_LT(sil.BoundaryDistance(xy), o.corners.vertex_radius + 2 * o.corners.pixel);
    }
    // the manipulation row names the grasped vertices
    EXPECT_EQ(NearestVertex(s.manipulations[k][0], s.manipulations[k][1]), s.grasped[first * 2]);
    EXPECT_LE(std::hypot(s.manipulations[k][4], s.manipulations[k][5]), 2.0 + 1e-6);
  }
  // the first manipulation starts from the flat cloth: grasps at its corners
  std::set<int> corners = {0, 31, 992, 1023};
  EXPECT_TRUE(corners.count(s.grasped[0]));
}

TEST(Generate, SameSeedSameBytesForAnyJobs) {
  fs::path a = TempDir("jobs1"), b = TempDir("jobs2");
  GenerateOptions o = Tiny(3);
  GenerateControl c1;
  c1.jobs = 1;
  GenerateControl c2;
  c2.jobs = 2;
  GenerateSummary s1 = Generate(o, a.string(), c1);
  GenerateSummary s2 = Generate(o, b.string(), c2);
  EXPECT_TRUE(s1.complete);
  EXPECT_TRUE(s2.complete);
  EXPECT_EQ(s1.parts_written, 3);
  EXPECT_EQ(DirBytes(a), DirBytes(b));
  // meta.json carries the stats
  nlohmann::json meta = ReadMeta(a.string());
  EXPECT_EQ(meta["stats"]["sequences"], 3);
  EXPECT_EQ(meta["stats"]["single_handed"].get<int>() + meta["stats"]["dual_handed"].get<int>(),
            3);
  EXPECT_TRUE(meta["stats"]["redraws"].contains("overstretched"));
  EXPECT_EQ(meta["splits"]["val"].size(), 1u);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Generate, KilledAndResumedEqualsUninterrupted) {
  fs::path a = TempDir("whole"), b = TempDir("resumed");
  GenerateOptions o = Tiny(3);
  Generate(o, a.string());
  GenerateControl stop;
  stop.jobs = 2;
  stop.stop_after_parts = 1;
  GenerateSummary first = Generate(o, b.string(), stop);
  EXPECT_FALSE(first.complete);
  EXPECT_EQ(first.parts_written, 1);
  EXPECT_FALSE(ReadMeta(b.string())["complete"].get<bool>());
  GenerateSummary second = Generate(o, b.string());
  EXPECT_EQ(second.parts_skipped, 1);
  EXPECT_EQ(second.parts_written, 2);
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(DirBytes(a), DirBytes(b));
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(Generate, TwoShardsMergedEqualASingleRun) {
  fs::path whole = TempDir("single"), s0 = TempDir("shard0"), s1 = TempDir("shard1"),
           merged = TempDir("merged");
  GenerateOptions o = Tiny(3);
  Generate(o, whole.string());
  GenerateControl c;
  c.shard_count = 2;
  c.shard_index = 0;
  EXPECT_FALSE(Generate(o, s0.string(), c).complete);
  c.shard_index = 1;
  EXPECT_FALSE(Generate(o, s1.string(), c).complete);
  EXPECT_THROWS_MESSAGE(MergeDatasets({s0.string()}, merged.string()), InputError,
                        "1 of 3 parts are in none of the inputs (first missing: part 1)");  // part 1 missing
  EXPECT_FALSE(fs::exists(merged));
  MergeDatasets({s0.string(), s1.string()}, merged.string());
  EXPECT_EQ(DirBytes(whole), DirBytes(merged));
  for (auto d : {whole, s0, s1, merged}) fs::remove_all(d);
}

TEST(Generate, DifferentConfigurationInTheOutputIsRefused) {
  fs::path d = TempDir("config");
  GenerateOptions o = Tiny(3);
  o.sequences_per_part = 3;
  Generate(o, d.string());
  std::string before = DirBytes(d);
  o.seed = 12;
  try {
    Generate(o, d.string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos) << e.what();
  }
  EXPECT_EQ(DirBytes(d), before);
  fs::remove_all(d);
}

TEST(Generate, CorruptPartIsAnErrorAndIsKept) {
  fs::path d = TempDir("corrupt");
  GenerateOptions o = Tiny(3);
  GenerateControl stop;
  stop.stop_after_parts = 1;
  Generate(o, d.string(), stop);
  std::string part = PartPath(d.string(), 0);
  fs::resize_file(part, fs::file_size(part) / 3);
  auto size = fs::file_size(part);
  EXPECT_THROWS_MESSAGE(Generate(o, d.string()), InputError, "part-00000.h5: cannot open as HDF5");
  EXPECT_EQ(fs::file_size(part), size);
  fs::remove_all(d);
}

TEST(GenerateControl, ShardOutOfRangeIsAnInputError) {
  GenerateControl c;
  c.shard_index = 2;
  c.shard_count = 2;
  EXPECT_THROWS_MESSAGE(c.Validate(), InputError,
                        "--shard 2/2 is out of range (I/N needs 0 <= I < N)");
}

}  // namespace refold::data
