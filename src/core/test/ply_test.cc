#include "core/ply.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <filesystem>
#include <fstream>

#include <sys/stat.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace refold {
namespace fs = std::filesystem;

class PlyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("refold_ply_" + std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) { return (dir_ / name).string(); }
  void Write(const std::string& name, const std::string& bytes) {
    std::ofstream(Path(name), std::ios::binary) << bytes;
  }
  fs::path dir_;
};

TEST_F(PlyTest, GridMeshRoundTripsInBothFormats) {
  Points m = FlatCloth();
  m.col(2) = Eigen::VectorXf::LinSpaced(kVertices, 0.0f, 0.05f);
  for (auto fmt : {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian}) {
    WriteGridMeshPly(Path("m.ply"), m, fmt);
    PlyData d = ReadPly(Path("m.ply"));
    EXPECT_EQ(d.faces.size(), GridFaces().size());
    EXPECT_EQ(d.faces[7], GridFaces()[7]);
    EXPECT_LE((d.vertices - m).cwiseAbs().maxCoeff(), fmt == PlyFormat::kAscii ? 1e-7 : 0.0);
  }
}

TEST_F(PlyTest, ReadsAHandWrittenAsciiFileWithExtraProperties) {
  Write("hand.ply",
        "ply\r\nformat ascii 1.0\r\ncomment by hand\r\nelement vertex 4\r\n"
        "property double x\r\nproperty double y\r\nproperty double z\r\nproperty uchar red\r\n"
        "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
        "0 0 0 255\r\n1 0 0 0\r\n1 1 0.5 3\r\n0 1 0 9\r\n4 0 1 2 3\r\n");
  PlyData d = ReadPly(Path("hand.ply"));
  ASSERT_EQ(d.vertices.rows(), 4);
  EXPECT_FLOAT_EQ(d.vertices(2, 2), 0.5f);
  ASSERT_EQ(d.faces.size(), 2u);  // the quad is fanned into two triangles
  EXPECT_EQ(d.faces[1], (std::array<int, 3>{0, 2, 3}));
}

TEST_F(PlyTest, PointCloudWithoutFaces) {
  Points p = Points::Random(37, 3);
  WritePly(Path("p.ply"), PlyData{p, {}});
  EXPECT_EQ(ReadPointCloudPly(Path("p.ply")), p);
}

TEST_F(PlyTest, TruncatedAndMalformedFilesAreClearErrors) {
  WriteGridMeshPly(Path("m.ply"), FlatCloth());
  std::string bytes = ReadFileBytes(Path("m.ply"));
  Write("trunc.ply", bytes.substr(0, bytes.size() / 2));
  try {
    ReadPly(Path("trunc.ply"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("trunc.ply"), std::string::npos);
  }
  Write("junk.ply", "hello world");
  EXPECT_THROWS_MESSAGE(ReadPly(Path("junk.ply")), InputError,
                        "junk.ply: not a PLY file (missing 'ply' magic)");
  Write("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
  EXPECT_THROWS_MESSAGE(ReadPly(Path("noend.ply")), InputError,
                        "noend.ply: PLY header is incomplete");
  Write("nan.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                   "property float z\nend_header\nfoo 0 0\n");
  EXPECT_THROWS_MESSAGE(ReadPly(Path("nan.ply")), InputError, "nan.ply: PLY value 'foo");
  EXPECT_THROWS_MESSAGE(ReadPly(Path("missing.ply")), InputError,
                        "missing.ply: No such file or directory");
}

// The message of the InputError ReadPly throws for `name`, or "" when it reads the file.
static std::string PlyErrorOf(const std::string& path) {
  try {
    ReadPly(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST_F(PlyTest, CountsTheFileCannotHoldAreRefusedBeforeAllocating) {
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  // 4e9 vertices would be 48 GB; the file holds 12 bytes of data
  Write("huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n" + xyz +
                        "end_header\n" + std::string(12, '\0'));
  EXPECT_NE(PlyErrorOf(Path("huge.ply")).find("element vertex claims 4000000000 rows"),
            std::string::npos);
  Write("huge_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4000000000\n" + xyz +
                              "end_header\n0 0 0\n");
  EXPECT_NE(PlyErrorOf(Path("huge_ascii.ply")).find("huge_ascii.ply"), std::string::npos);
  // a face list claiming 2^31 indices, and a negative one
  const std::string faces = "ply\nformat ascii 1.0\nelement vertex 3\n" + xyz +
                            "element face 1\nproperty list int int vertex_indices\nend_header\n"
                            "0 0 0\n1 0 0\n0 1 0\n";
  Write("list.ply", faces + "2147483647 0 1 2\n");
  EXPECT_NE(PlyErrorOf(Path("list.ply")).find("list count"), std::string::npos);
  Write("negative.ply", faces + "-5 0 1 2\n");
  EXPECT_NE(PlyErrorOf(Path("negative.ply")).find("list count"), std::string::npos);
  Write("index.ply", faces + "3 0 1 1e300\n");
  EXPECT_NE(PlyErrorOf(Path("index.ply")).find("out of range"), std::string::npos);
  Write("ok.ply", faces + "3 0 1 2\n");
  EXPECT_EQ(PlyErrorOf(Path("ok.ply")), "");
}

TEST_F(PlyTest, AHeaderThatEndsTheFileIsAnEmptyBody) {
  Write("end.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
                   "property float y\nproperty float z\nend_header");
  EXPECT_NE(PlyErrorOf(Path("end.ply")).find("truncated"), std::string::npos);
}

TEST_F(PlyTest, ADirectoryOrAFifoIsOneLine) {
  fs::create_directories(Path("dir.ply"));
  EXPECT_NE(PlyErrorOf(Path("dir.ply")).find("is a directory"), std::string::npos);
  ASSERT_EQ(mkfifo(Path("fifo.ply").c_str(), 0600), 0);
  EXPECT_NE(PlyErrorOf(Path("fifo.ply")).find("not a regular file"), std::string::npos);
}

TEST_F(PlyTest, NonGridMeshIsRejectedWhereAGridIsNeeded) {
  WritePly(Path("p.ply"), PlyData{Points::Random(100, 3), {}});
  try {
    ReadGridMeshPly(Path("p.ply"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("32x32"), std::string::npos);
  }
}

TEST_F(PlyTest, FailedWriteLeavesNoFile) {
  EXPECT_THROWS_MESSAGE(WriteGridMeshPly(Path("nodir/m.ply"), FlatCloth()), InputError,
                        "nodir does not exist");
  EXPECT_FALSE(fs::exists(Path("nodir")));
}

}  // namespace refold
