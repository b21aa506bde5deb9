#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <filesystem>

#include "core/error.h"

namespace refold {
namespace fs = std::filesystem;

TEST(AtomicWrite, FailureKeepsTheOldFileAndLeavesNoTemporary) {
  fs::path dir = fs::temp_directory_path() / ("refold_aw_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::string path = (dir / "out.txt").string();
  AtomicWriteString(path, "old");
  EXPECT_THROWS_MESSAGE(AtomicWrite(path,
                           [](const std::string& tmp) {
                             AtomicWriteString(tmp, "half");
                             throw std::runtime_error("interrupted");
                           }),
               std::runtime_error, "interrupted");
  EXPECT_EQ(ReadFileBytes(path), "old");
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(AtomicWrite, MissingDirectoryIsAnInputError) {
  EXPECT_THROWS_MESSAGE(AtomicWriteString("/nonexistent-dir-refold/x.txt", "x"), InputError,
                        "directory /nonexistent-dir-refold does not exist");
}

}  // namespace refold
