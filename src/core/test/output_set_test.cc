#include "core/output_set.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/atomic_file.h"
#include "core/error.h"

namespace refold {
namespace {
namespace fs = std::filesystem;

class OutputSetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("output_set_test." + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // the entries of dir_, hidden ones included
  int Entries() const { return static_cast<int>(std::distance(fs::directory_iterator(dir_), {})); }
  fs::path dir_;
};

TEST_F(OutputSetTest, CommitMovesEveryFileIntoAFolderCreatedOnlyThen) {
  const std::string out = (dir_ / "run" / "deep").string();
  OutputSet set;
  AtomicWriteString(set.Stage(out + "/a.txt"), "a");
  AtomicWriteString(set.Stage(out + "/b.txt"), "b");
  EXPECT_FALSE(fs::exists(dir_ / "run"));  // nothing at the target before Commit
  set.Commit();
  EXPECT_EQ(ReadFileBytes(out + "/a.txt"), "a");
  EXPECT_EQ(ReadFileBytes(out + "/b.txt"), "b");
  EXPECT_EQ(Entries(), 1);  // run/, and no staging folder left
}

TEST_F(OutputSetTest, AFailureBeforeCommitLeavesNothingAndKeepsOldTargets) {
  AtomicWriteString((dir_ / "a.txt").string(), "old");
  try {
    OutputSet set;
    AtomicWriteString(set.Stage((dir_ / "a.txt").string()), "new");
    AtomicWriteString(set.Stage((dir_ / "new" / "b.txt").string()), "b");
    throw std::runtime_error("a later write failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(ReadFileBytes((dir_ / "a.txt").string()), "old");
  EXPECT_EQ(Entries(), 1);  // a.txt only: no new/, no staging folder
}

TEST_F(OutputSetTest, CommitReplacesAnExistingFile) {
  AtomicWriteString((dir_ / "a.txt").string(), "old");
  OutputSet set;
  AtomicWriteString(set.Stage((dir_ / "a.txt").string()), "new");
  set.Commit();
  EXPECT_EQ(ReadFileBytes((dir_ / "a.txt").string()), "new");
}

TEST_F(OutputSetTest, RefusesAFolderAsAFileAndAFileAsAFolder) {
  fs::create_directories(dir_ / "d");
  AtomicWriteString((dir_ / "f").string(), "x");
  OutputSet set;
  try {
    set.Stage((dir_ / "d").string());
    FAIL() << "a folder was taken as a file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("existing folder"), std::string::npos) << e.what();
  }
  try {
    set.Stage((dir_ / "f" / "x.txt").string());
    FAIL() << "a file was taken as a folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a folder"), std::string::npos) << e.what();
  }
}

TEST_F(OutputSetTest, CommitRefusesAStagedFileThatWasNeverWritten) {
  OutputSet set;
  set.Stage((dir_ / "a.txt").string());
  EXPECT_THROWS_MESSAGE(set.Commit(), InputError, "a.txt: nothing was written to it");
  EXPECT_FALSE(fs::exists(dir_ / "a.txt"));
}

TEST(CheckOutputDirectory, AcceptsAMissingFolderUnderAWritableOneWithoutCreatingIt) {
  const fs::path d = fs::temp_directory_path() / ("check_out." + std::to_string(getpid()));
  CheckOutputDirectory((d / "x" / "y").string(), "--out");
  EXPECT_FALSE(fs::exists(d));
}

}  // namespace
}  // namespace refold
