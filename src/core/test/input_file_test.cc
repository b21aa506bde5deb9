#include "core/input_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace refold {
namespace fs = std::filesystem;

class InputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("refold_input_file_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) { return (dir_ / name).string(); }
  fs::path dir_;
};

// The message of the InputError `f` throws, or "" when it throws none.
template <typename F>
std::string InputErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(InputFileTest, ReadsARegularFileWithinTheLimit) {
  std::ofstream(Path("a.txt")) << "hello";
  EXPECT_EQ(CheckRegularFile(Path("a.txt"), 5, "text file"), 5u);
  EXPECT_EQ(ReadInputFile(Path("a.txt"), 5, "text file"), "hello");
}

TEST_F(InputFileTest, RefusesAFileOverTheLimitNamingIt) {
  std::ofstream(Path("a.txt")) << "hello";
  std::string m = InputErrorOf([&] { ReadInputFile(Path("a.txt"), 4, "text file"); });
  EXPECT_NE(m.find(Path("a.txt")), std::string::npos) << m;
  EXPECT_NE(m.find("4 bytes a text file may have"), std::string::npos) << m;
}

TEST_F(InputFileTest, RefusesADirectoryAFifoAndADevice) {
  EXPECT_NE(InputErrorOf([&] { ReadInputFile(dir_.string(), 1 << 20, "PLY file"); })
                .find("is a directory"),
            std::string::npos);
  ASSERT_EQ(mkfifo(Path("fifo").c_str(), 0600), 0);
  // must return at once: opening a FIFO with no writer would block forever
  EXPECT_NE(InputErrorOf([&] { ReadInputFile(Path("fifo"), 1 << 20, "PLY file"); })
                .find("not a regular file"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([&] { ReadInputFile("/dev/zero", 1 << 20, "PLY file"); })
                .find("not a regular file"),
            std::string::npos);
}

TEST_F(InputFileTest, RefusesAMissingFile) {
  EXPECT_NE(InputErrorOf([&] { ReadInputFile(Path("none"), 10, "PLY file"); })
                .find("cannot read " + Path("none")),
            std::string::npos);
}

TEST(ByteSizeText, UsesTheLargestExactUnit) {
  EXPECT_EQ(ByteSizeText(1ull << 30), "1 GiB");
  EXPECT_EQ(ByteSizeText(64ull << 20), "64 MiB");
  EXPECT_EQ(ByteSizeText(1000), "1000 bytes");
}

}  // namespace refold
