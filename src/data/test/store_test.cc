#include "data/store.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"
#include "data/sequence_io.h"
#include "data/test/synthetic.h"

namespace refold {
namespace fs = std::filesystem;

namespace testing {
// A dataset of `n` synthetic sequences, `per_part` per part, without a simulator.
void WriteSyntheticDataset(const std::string& dir, int n, int per_part) {
  fs::create_directories(dir);
  nlohmann::json meta = {{"format", "refold-dataset"},
                         {"format_version", data::kDatasetFormatVersion},
                         {"sequences", n},
                         {"sequences_per_part", per_part},
                         {"splits", data::MakeSplits(n)},
                         {"complete", true}};
  AtomicWriteString(dir + "/meta.json", meta.dump(2));
  nlohmann::json config;
  for (const auto& k : data::ConfigKeys()) {
    if (meta.contains(k)) config[k] = meta[k];
  }
  for (int p = 0; p < data::PartCount(n, per_part); ++p) {
    int first = p * per_part, count = std::min(n, first + per_part) - first;
    data::PartWriter w(dir, p, first, count, config);
    for (int id = first; id < first + count; ++id) {
      Sequence s = SyntheticSequence(100 + id, 1 + id % 3);
      data::DatasetStats st;
      st.sequences = 1;
      st.frames = s.frames();
      st.manipulations = s.manipulation_count();
      w.Add(s, {{"id", id}}, st);
    }
    w.Finish();
  }
}
}  // namespace testing

namespace {
fs::path TempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("refold_store_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}
}  // namespace

TEST(MakeSplits, PaperScaleAndSmallSets) {
  nlohmann::json s = data::MakeSplits(3691);
  EXPECT_EQ(s["train"].size(), 3491u);
  EXPECT_EQ(s["val"].size(), 100u);
  EXPECT_EQ(s["test"].size(), 100u);
  EXPECT_EQ(s["val"][0], 3491);
  s = data::MakeSplits(3);
  EXPECT_EQ(s["train"].size(), 1u);
  EXPECT_EQ(s["val"].size(), 1u);
  EXPECT_EQ(s["test"].size(), 1u);
  s = data::MakeSplits(500);
  EXPECT_EQ(s["val"].size(), 14u);
  EXPECT_THROWS_MESSAGE(data::MakeSplits(2), InputError, "a dataset needs at least 3 sequences");
  EXPECT_EQ(data::MakeSplits(2, true)["test"].size(), 2u);
}

TEST(Dataset, ReadsFramesAndWindowsLikeTheWholeSequence) {
  fs::path dir = TempDir("read");
  testing::WriteSyntheticDataset(dir.string(), 5, 2);
  data::Dataset ds(dir.string(), /*max_open_parts=*/1, /*max_headers=*/2);
  EXPECT_EQ(ds.sequences(), 5);
  EXPECT_EQ(ds.parts(), 3);
  for (int id = 0; id < 5; ++id) {
    Sequence want = testing::SyntheticSequence(100 + id, 1 + id % 3);
    Sequence got = ds.ReadSequence(id);
    EXPECT_EQ(0, std::memcmp(want.positions.data(), got.positions.data(),
                             want.positions.size() * sizeof(float)));
    Points f = ds.Frame(id, 3);
    EXPECT_EQ(f, want.Frame(3));
    EXPECT_EQ(ds.Header(id)->spans, want.spans);
    EXPECT_EQ(ds.Spans(id), want.spans);
    EXPECT_EQ(ds.SequenceMeta(id)["id"], id);
  }
  EXPECT_THROWS_MESSAGE(ds.Frame(5, 0), InputError, "no sequence 5 (the dataset has 5)");
  EXPECT_THROWS_MESSAGE(ds.Split("bogus"), InputError, "unknown split 'bogus'");
  EXPECT_EQ(ds.Split("all").size(), 5u);
  fs::remove_all(dir);
}

TEST(Dataset, MissingAndCorruptPartsAreInputErrors) {
  fs::path dir = TempDir("corrupt");
  testing::WriteSyntheticDataset(dir.string(), 4, 2);
  fs::remove(data::PartPath(dir.string(), 1));
  std::string p0 = data::PartPath(dir.string(), 0);
  fs::resize_file(p0, fs::file_size(p0) / 2);
  data::Dataset ds(dir.string());
  EXPECT_THROWS_MESSAGE(ds.Frame(0, 0), InputError, "part-00000.h5: cannot open as HDF5");
  try {
    ds.Frame(2, 0);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("part-00001.h5"), std::string::npos) << e.what();
  }
  EXPECT_THROWS_MESSAGE(data::ReadPartInfo(p0), InputError, "part-00000.h5: cannot open as HDF5");
  EXPECT_THROWS_MESSAGE(data::Dataset((dir / "nothing").string()), InputError,
                        "nothing: not a dataset directory");
  fs::remove_all(dir);
}

TEST(PartWriter, AbandonedPartLeavesNoFile) {
  fs::path dir = TempDir("abandon");
  fs::create_directories(dir);
  {
    data::PartWriter w(dir.string(), 0, 0, 2, nlohmann::json::object());
    w.Add(testing::SyntheticSequence(1, 1), {}, {});
  }
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

TEST(ConfigDifference, NamesTheKey) {
  nlohmann::json a = {{"seed", 1}, {"material", "default"}};
  nlohmann::json b = {{"seed", 2}, {"material", "default"}};
  EXPECT_EQ(data::ConfigDifference(a, b), "seed");
  EXPECT_EQ(data::ConfigDifference(a, a), "");
}

}  // namespace refold
