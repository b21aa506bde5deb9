#include "predict/motions_json.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/error.h"

namespace refold::predict {
namespace {
namespace fs = std::filesystem;

std::string WriteTemp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("refold_motions_" + name + ".json");
  std::ofstream(p) << text;
  return p.string();
}

// The message of the InputError `f` throws ("" when it throws none).
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MotionsJson, RoundTripsRowsAndSettleFrames) {
  HandMotions m = {{Eigen::Vector3d(0.001, -0.002, 0.0125), Eigen::Vector3d(1e-7, 0, -3e-4)},
                   {Eigen::Vector3d(-0.25, 0.5, 0), Eigen::Vector3d(0, 0, 0)},
                   {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  const nlohmann::json j = MotionsJson(m, 1);
  EXPECT_EQ(j["motion_frames"], 2);
  EXPECT_EQ(j["settle_frames"], 1);
  const MotionsFile back = ReadMotionsJson(WriteTemp("roundtrip", j.dump()));
  EXPECT_EQ(back.settle_frames, 1);
  ASSERT_EQ(back.motions.size(), m.size());
  for (size_t f = 0; f < m.size(); ++f) {
    for (int h = 0; h < 2; ++h) EXPECT_EQ(back.motions[f][h], m[f][h]) << f << " " << h;
  }
  EXPECT_THROWS_MESSAGE(MotionsJson(m, 4), std::invalid_argument,
                        "MotionsJson: settle_frames 4 outside [0, 3]");
  EXPECT_THROWS_MESSAGE(MotionsJson(m, -1), std::invalid_argument,
                        "MotionsJson: settle_frames -1 outside [0, 3]");
}

TEST(MotionsJson, ReadsBareRowsAndPerHandRowsWithoutSettleFrames) {
  const MotionsFile bare = ReadMotionsJson(WriteTemp("bare", "[[0.125, 0.25, 0.375, 0.0625, 0.5, 0]]"));
  EXPECT_EQ(bare.settle_frames, -1);
  ASSERT_EQ(bare.motions.size(), 1u);
  EXPECT_EQ(bare.motions[0][1], Eigen::Vector3d(0.0625, 0.5, 0));
  const MotionsFile hands = ReadMotionsJson(WriteTemp("hands", "[[[0.125, 0.25, 0.375], [0, 0, 0]]]"));
  EXPECT_EQ(hands.motions[0][0], Eigen::Vector3d(0.125, 0.25, 0.375));
}

TEST(MotionsJson, RefusesTooManyFramesAndRunawayHands) {
  std::string rows = "[";
  for (int f = 0; f < 10001; ++f) rows += std::string(f ? "," : "") + "[0,0,0,0,0,0]";
  EXPECT_NE(ErrorOf([&] { ReadMotionsJson(WriteTemp("long", rows + "]")); })
                .find("10001 frames of motions, more than 10000"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadMotionsJson(WriteTemp("far", "[[0, 0, 0, 1e6, 0, 0]]")); })
                .find("more than 0.5"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadMotionsJson(fs::temp_directory_path().string()); })
                .find("is a directory"),
            std::string::npos);
}

TEST(MotionsJson, NamesWhatIsWrong) {
  EXPECT_NE(ErrorOf([] { ReadMotionsJson(WriteTemp("notjson", "{motions")); }).find("not valid JSON"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadMotionsJson(WriteTemp("width", "[[1, 2, 3]]")); })
                .find("frame 0 has 3 values, expected 6"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadMotionsJson(WriteTemp("null", "[[0, 0, 0, 0, null, 0]]")); })
                .find("non-finite"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadMotionsJson(WriteTemp("empty", "{\"motions\": []}")); })
                .find("non-empty"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              ReadMotionsJson(
                  WriteTemp("settle", "{\"motions\": [[0, 0, 0, 0, 0, 0]], \"settle_frames\": 2}"));
            }).find("settle_frames must be an integer in [0, 1]"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReadMotionsJson("/nonexistent/motions.json"); }).find("motions.json"),
            std::string::npos);
}

}  // namespace
}  // namespace refold::predict
