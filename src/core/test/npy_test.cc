#include "core/npy.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"

#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace refold {
namespace fs = std::filesystem;

static std::string TmpPath(const std::string& name) {
  return (fs::temp_directory_path() / ("refold_npy_" + std::to_string(getpid()) + name)).string();
}

TEST(Npy, VoxelGridRoundTrip) {
  VoxelGrid g;
  g.data[VoxelGrid::Index(1, 2, 3)] = 1;
  g.data[VoxelGrid::Index(31, 0, 30)] = 1;
  std::string p = TmpPath("v.npy");
  WriteVoxelsNpy(p, g);
  VoxelGrid r = ReadVoxelsNpy(p);
  EXPECT_EQ(r.data, g.data);
  std::string bytes = ReadFileBytes(p);
  EXPECT_EQ(bytes.size() % 64, (32768 % 64));  // header padded to 64 bytes
  EXPECT_NE(bytes.find("'shape': (32, 32, 32)"), std::string::npos);
  fs::remove(p);
}

TEST(Npy, ReadsAFileWrittenByNumpy) {
  // bytes of np.save(f, np.arange(6, dtype='<f4').reshape(2, 3)) (format 1.0, 128-byte header)
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
  header.append(128 - 10 - header.size() - 1, ' ');
  header += '\n';
  std::string b = std::string("\x93NUMPY\x01\x00", 8);
  b.push_back(static_cast<char>(header.size()));
  b.push_back(0);
  b += header;
  for (int i = 0; i < 6; ++i) {
    float f = static_cast<float>(i);
    b.append(reinterpret_cast<const char*>(&f), 4);
  }
  std::string p = TmpPath("np.npy");
  std::ofstream(p, std::ios::binary) << b;
  NpyArray a = ReadNpy(p);
  EXPECT_EQ(a.dtype, "<f4");
  EXPECT_EQ(a.shape, (std::vector<size_t>{2, 3}));
  float five;
  std::memcpy(&five, a.bytes.data() + 20, 4);
  EXPECT_EQ(five, 5.0f);
  // truncated
  std::ofstream(p, std::ios::binary) << b.substr(0, b.size() - 3);
  EXPECT_THROWS_MESSAGE(ReadNpy(p), InputError,
                        "does not match its 21 bytes of data (truncated or corrupt)");
  fs::remove(p);
}

// A version 1.0 .npy file with header dictionary `dict` followed by `payload`.
static std::string NpyBytes(const std::string& dict, const std::string& payload) {
  std::string header = dict;
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header += '\n';
  std::string b = std::string("\x93NUMPY\x01\x00", 8);
  b.push_back(static_cast<char>(header.size() & 0xff));
  b.push_back(static_cast<char>(header.size() >> 8));
  return b + header + payload;
}

static std::string NpyErrorOf(const std::string& bytes) {
  std::string p = TmpPath("bad.npy");
  std::ofstream(p, std::ios::binary) << bytes;
  std::string message;
  try {
    ReadNpy(p);
  } catch (const InputError& e) {
    message = e.what();
  }
  fs::remove(p);
  return message;
}

TEST(Npy, ShapesThePayloadDoesNotMatchAreRefused) {
  const std::string grid(32768, '\0');
  auto dict = [](const std::string& shape) {
    return "{'descr': '|u1', 'fortran_order': False, 'shape': " + shape + ", }";
  };
  EXPECT_EQ(NpyErrorOf(NpyBytes(dict("(32, 32, 32)"), grid)), "");
  EXPECT_NE(NpyErrorOf(NpyBytes(dict("(100000000000000000000000,)"), grid)).find("over 10^12"),
            std::string::npos);
  EXPECT_NE(NpyErrorOf(NpyBytes(dict("(-32, 32, 32)"), grid)).find("whole numbers"),
            std::string::npos);
  // a product over 2^64, which wraps around to 0
  EXPECT_NE(NpyErrorOf(NpyBytes(dict("(4294967296, 4294967296, 32768)"), grid))
                .find("does not match"),
            std::string::npos);
  // more bytes than the shape holds is as wrong as fewer
  EXPECT_NE(NpyErrorOf(NpyBytes(dict("(32, 32, 31)"), grid)).find("does not match"),
            std::string::npos);
}

TEST(Npy, WrongShapeForVoxelsIsAnError) {
  std::string p = TmpPath("w.npy");
  WriteNpy(p, NpyArray{"|u1", {4, 4}, std::vector<uint8_t>(16, 0)});
  EXPECT_THROWS_MESSAGE(ReadVoxelsNpy(p), InputError,
                        "expected a uint8 voxel grid of shape (32, 32, 32)");
  fs::remove(p);
}

}  // namespace refold
