#include "data/sequence_io.h"

#include <gtest/gtest.h>

#include "core/test/expect_throws_message.h"
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "data/h5.h"
#include "data/store.h"
#include "data/test/synthetic.h"

namespace refold::data {
namespace fs = std::filesystem;

namespace {

fs::path TempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("refold_data_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Bitwise equality (NaN == NaN when the bits match).
template <typename T>
bool SameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void ExpectSameSequence(const Sequence& a, const Sequence& b) {
  EXPECT_TRUE(SameBits(a.positions, b.positions));
  EXPECT_TRUE(SameBits(a.grasped, b.grasped));
  EXPECT_TRUE(SameBits(a.hands, b.hands));
  EXPECT_TRUE(SameBits(a.motions, b.motions));
  EXPECT_TRUE(SameBits(a.table, b.table));
  EXPECT_TRUE(SameBits(a.manipulations, b.manipulations));
  EXPECT_TRUE(SameBits(a.spans, b.spans));
}

}  // namespace

TEST(SyntheticSequence, IsValid) {
  Sequence s = testing::SyntheticSequence(1, 3);
  EXPECT_EQ(s.manipulation_count(), 3);
  EXPECT_EQ(s.spans.back()[1], s.frames() - 1);
  auto problems = ValidateSequence(s);
  for (auto& p : problems) ADD_FAILURE() << p;
}

TEST(SequenceFile, RoundTripIsExact) {
  fs::path dir = TempDir("roundtrip");
  Sequence s = testing::SyntheticSequence(2, 3);
  std::string path = (dir / "frames.h5").string();
  nlohmann::json attrs = {{"material", "cotton"}, {"seed", 5}};
  WriteSequenceFile(path, s, attrs);
  Sequence r = ReadSequenceFile(path);
  ExpectSameSequence(s, r);
  EXPECT_EQ(ReadSequenceFileAttrs(path), attrs);
  // no temporary file left behind
  int files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(SequenceFile, PartialReadsMatchTheWholeSequence) {
  fs::path dir = TempDir("partial");
  Sequence s = testing::SyntheticSequence(3, 2);
  std::string path = (dir / "frames.h5").string();
  WriteSequenceFile(path, s, {});
  h5::Handle f = h5::OpenFile(path);
  std::vector<float> window(5 * kVertices * 3);
  ReadPositions(f.id(), 0, 7, 5, window.data(), path);
  EXPECT_EQ(0, std::memcmp(window.data(), s.positions.data() + 7 * kVertices * 3,
                           window.size() * sizeof(float)));
  Sequence header = ReadSequence(f.id(), 0, path, /*positions=*/false);
  EXPECT_TRUE(header.positions.empty());
  EXPECT_TRUE(SameBits(header.spans, s.spans));
  EXPECT_THROWS_MESSAGE(ReadPositions(f.id(), 0, s.frames() - 2, 5, window.data(), path),
                        InputError, "of positions are out of range");
  fs::remove_all(dir);
}

TEST(SequenceFile, EmptySequenceRoundTrips) {
  fs::path dir = TempDir("empty");
  std::string path = (dir / "frames.h5").string();
  WriteSequenceFile(path, Sequence{}, {});
  Sequence r = ReadSequenceFile(path);
  EXPECT_EQ(r.frames(), 0);
  EXPECT_EQ(r.manipulation_count(), 0);
  fs::remove_all(dir);
}

TEST(SequenceFile, TruncatedFileIsAnInputError) {
  fs::path dir = TempDir("truncated");
  std::string path = (dir / "frames.h5").string();
  WriteSequenceFile(path, testing::SyntheticSequence(4, 1), {});
  fs::resize_file(path, fs::file_size(path) / 2);
  EXPECT_THROWS_MESSAGE(ReadSequenceFile(path), InputError, "frames.h5: cannot open as HDF5");
  std::ofstream(dir / "junk.h5") << "not hdf5";
  EXPECT_THROWS_MESSAGE(ReadSequenceFile((dir / "junk.h5").string()), InputError,
                        "junk.h5: not an HDF5 file");
  EXPECT_THROWS_MESSAGE(ReadSequenceFile((dir / "missing.h5").string()), InputError,
                        "missing.h5: No such file or directory");
  fs::remove_all(dir);
}

TEST(SequenceFile, UnwritablePathIsAnInputError) {
  EXPECT_THROWS_MESSAGE(WriteSequenceFile("/nonexistent_dir_refold/frames.h5", Sequence{}, {}),
                        InputError, "directory /nonexistent_dir_refold does not exist");
}

// Writes `path` under a 100 KiB file-size limit and exits: 0 when the write failed with an
// InputError and left no file, 3 otherwise. Exiting runs HDF5's exit handler, if it has one.
[[noreturn]] void WriteUnderAFileSizeLimitAndExit(const std::string& path) {
  signal(SIGXFSZ, SIG_IGN);  // a write past the limit then fails with EFBIG
  rlimit limit;
  limit.rlim_cur = limit.rlim_max = 100 << 10;
  setrlimit(RLIMIT_FSIZE, &limit);
  bool failed = false;
  try {
    WriteSequenceFile(path, testing::SyntheticSequence(6, 3), {});
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    failed = true;
  }
  std::exit(failed && !fs::exists(path) ? 0 : 3);
}

// A write that fails for lack of space (a file-size limit fails it as a full disk does) is an
// InputError naming the file, and the process exits cleanly after it, although HDF5 still
// holds the file it could not close (its exit handler would crash on it).
TEST(SequenceFileDeathTest, AFailedWriteExitsCleanly) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const fs::path dir = TempDir("full");
  const std::string path = (dir / "frames.h5").string();
  EXPECT_EXIT(WriteUnderAFileSizeLimitAndExit(path), ::testing::ExitedWithCode(0),
              "frames.h5: cannot write");
  fs::remove_all(dir);
}

// Found by h5_fuzz (docs/reliability.md): a frames.h5 whose root group header is corrupt. HDF5's
// H5Fopen fails on it (and leaks 168 bytes inside HDF5, suppressed in fuzz/lsan.supp); refold
// must answer with an InputError naming the file.
TEST(SequenceFile, ACorruptRootGroupIsAnInputError) {
  const char* root = std::getenv("REFOLD_SOURCE_DIR");
  ASSERT_NE(root, nullptr) << "run through CTest (REFOLD_SOURCE_DIR)";
  const std::string path = std::string(root) + "/src/data/test/fuzz/corrupt-root-group.h5";
  try {
    ReadSequenceFile(path);
    FAIL() << "read a corrupt file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt-root-group.h5"), std::string::npos) << e.what();
  }
}

// Found by h5_fuzz (docs/reliability.md): 18 kB parts on which HDF5 itself asks for memory
// that the file cannot justify. In the first a corrupt variable-length string attribute made
// HDF5's conversion allocate 2.4 GB before reading (refold reads such strings from the heap
// itself: data/h5_global_heap.h); in the second a corrupt metadata size makes HDF5's cache ask
// malloc for 2^63 bytes, which fails; in the third the root group's object header claims 2 GB,
// which H5Fopen would allocate before its read fails (refold walks the header first:
// data/h5_object_header.h). Each is an InputError naming the file; the allocations are what
// h5_fuzz's 1 GB limit checks (`scripts/fuzz.sh` seeds its corpus with these files).
TEST(SequenceFile, PartsThatMakeHdf5AskForHugeAllocationsAreInputErrors) {
  const char* root = std::getenv("REFOLD_SOURCE_DIR");
  ASSERT_NE(root, nullptr) << "run through CTest (REFOLD_SOURCE_DIR)";
  for (const char* name : {"vlen-string-conversion-oom.h5", "metadata-size-2e63.h5",
                           "root-object-header-2gb.h5"}) {
    const std::string path = std::string(root) + "/src/data/test/fuzz/" + name;
    SCOPED_TRACE(name);
    try {
      ReadPartInfo(path);
      FAIL() << "read a corrupt part";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

// Found by h5_fuzz: attribute messages that HDF5 1.10 reads past. In the first the `format`
// attribute stores 15 bytes of its 16-byte variable-length string, which H5Aread copies out
// whole (a heap-buffer-overflow under ASan; refold checks the stored size first:
// h5::CheckScalarAttr); in the second its dataspace claims 1032 bytes of a 64-byte message,
// which H5Aexists decoded into freed memory (heap-use-after-free; the object header walk
// checks that each attribute's parts fit).
TEST(SequenceFile, AttributesThatHdf5WouldReadPastAreInputErrors) {
  const char* root = std::getenv("REFOLD_SOURCE_DIR");
  ASSERT_NE(root, nullptr) << "run through CTest (REFOLD_SOURCE_DIR)";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"attribute-shorter-than-its-type.h5",
       ": attribute format stores 15 bytes, a variable-length string 16 (corrupt)"},
      {"attribute-parts-past-their-message.h5",
       ": the object header of the root group is corrupt: an attribute's parts do not fit in "
       "its message"}};
  for (const auto& [name, problem] : cases) {
    const std::string path = std::string(root) + "/src/data/test/fuzz/" + name;
    EXPECT_THROWS_MESSAGE(ReadPartInfo(path), InputError, name + problem);
  }
}

// Writes `value` (little-endian, `bytes` long) at byte `at` of the file at `path`.
void PatchBytes(const std::string& path, uint64_t at, uint64_t value, int bytes) {
  std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
  io.seekp(static_cast<std::streamoff>(at));
  io.write(reinterpret_cast<const char*>(&value), bytes);
  ASSERT_TRUE(io.good()) << path;
}

// The root group's object header in the fuzzer's 2 GB part is version 1 at byte 96; its one
// message, at byte 112, is a continuation whose offset (byte 120) and length (byte 128) refold
// checks before H5Fopen allocates the length. A fresh file's headers (superblock version 0,
// object headers version 1: size field at byte 8 of the header) are patched likewise.
TEST(SequenceFile, ObjectHeaderChunksOutsideTheFileAreInputErrors) {
  const char* root = std::getenv("REFOLD_SOURCE_DIR");
  ASSERT_NE(root, nullptr) << "run through CTest (REFOLD_SOURCE_DIR)";
  const fs::path dir = TempDir("ohdr");
  const std::string part = (dir / "part.h5").string();
  auto fresh_part = [&] {
    fs::copy_file(std::string(root) + "/src/data/test/fuzz/root-object-header-2gb.h5", part,
                  fs::copy_options::overwrite_existing);
  };
  fresh_part();
  EXPECT_THROWS_MESSAGE(ReadPartInfo(part), InputError,
                        "part.h5: the object header of the root group is corrupt: a chunk claims "
                        "2147483880 bytes (more than 64 MiB)");
  PatchBytes(part, 128, 32768, 8);  // 32 kB from byte 800 of an 18,905-byte file
  EXPECT_THROWS_MESSAGE(ReadPartInfo(part), InputError,
                        "part.h5: the object header of the root group is corrupt: a chunk of "
                        "32768 bytes at byte 800 runs past the file's end (18905 bytes)");
  PatchBytes(part, 120, 112, 8);  // the continuation is the first chunk itself
  PatchBytes(part, 128, 24, 8);
  EXPECT_THROWS_MESSAGE(ReadPartInfo(part), InputError,
                        "part.h5: the object header of the root group is corrupt: its "
                        "continuations form a loop");

  const std::string path = (dir / "frames.h5").string();
  WriteSequenceFile(path, testing::SyntheticSequence(3, 1), {});
  EXPECT_EQ(ReadSequenceFile(path).frames(), testing::SyntheticSequence(3, 1).frames());
  uint64_t positions = 0;
  {
    h5::Handle f = h5::OpenFile(path);
    H5L_info_t info;
    const std::string name = SequenceGroupName(0) + "/positions";
    ASSERT_GE(H5Lget_info(f.id(), name.c_str(), &info, H5P_DEFAULT), 0);
    positions = info.u.address;
  }
  PatchBytes(path, positions + 8, 1 << 20, 4);
  EXPECT_THROWS_MESSAGE(ReadSequenceFile(path), InputError,
                        "frames.h5: sequence 0: the object header of positions is corrupt: a chunk of "
                        "1048576 bytes at byte " + std::to_string(positions + 16) +
                            " runs past the file's end");
  WriteSequenceFile(path, testing::SyntheticSequence(3, 1), {});
  uint64_t root_header = 0;  // superblock version 0: the root entry's header address, byte 64
  {
    std::ifstream in(path, std::ios::binary);
    in.seekg(64);
    in.read(reinterpret_cast<char*>(&root_header), 8);
  }
  PatchBytes(path, root_header + 8, 1 << 20, 4);
  EXPECT_THROWS_MESSAGE(ReadSequenceFile(path), InputError,
                        "frames.h5: the object header of the root group is corrupt: a chunk of "
                        "1048576 bytes at byte " + std::to_string(root_header + 16) +
                            " runs past the file's end");
  fs::remove_all(dir);
}

// HDF5's newest format (superblock version 3, object headers version 2 with "OCHK"
// continuation blocks): a file with a dataset and attributes enough to need a continuation
// reads as written, and a continuation whose length is patched to 2 GB is refused.
TEST(SequenceFile, Version2ObjectHeadersAreWalkedToo) {
  const fs::path dir = TempDir("ohdr2");
  const std::string path = (dir / "latest.h5").string();
  const std::string value(200, 'v');
  {
    h5::Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
    H5Pset_libver_bounds(fapl.id(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    h5::Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id()));
    ASSERT_TRUE(f.valid());
    const int32_t values[4] = {1, 2, 3, 4};
    h5::WriteDataset(f.id(), "d", H5T_STD_I32LE, H5T_NATIVE_INT32, {4}, values);
    h5::WriteStringAttr(f.id(), "text", value);
    // seven 400-byte attributes (compact storage holds up to eight) overflow the first chunk
    const hsize_t n = 50;
    const std::vector<int64_t> numbers(n, 7);
    h5::Handle space(H5Screate_simple(1, &n, nullptr));
    for (int i = 0; i < 7; ++i) {
      h5::Handle a(H5Acreate2(f.id(), ("a" + std::to_string(i)).c_str(), H5T_STD_I64LE,
                              space.id(), H5P_DEFAULT, H5P_DEFAULT));
      ASSERT_GE(H5Awrite(a.id(), H5T_NATIVE_INT64, numbers.data()), 0);
    }
  }
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GE(bytes.size(), 48u);
  ASSERT_GE(static_cast<int>(bytes[8]), 2) << "not the newest superblock";
  {
    h5::Handle f = h5::OpenFile(path);
    EXPECT_EQ(h5::DatasetDims(f.id(), "d", path), std::vector<hsize_t>{4});
    EXPECT_EQ(h5::ReadStringAttr(f.id(), "text", path), value);
  }
  // the continuation message holds the block's address, then its length
  const size_t block = bytes.find("OCHK");
  ASSERT_NE(block, std::string::npos) << "no continuation block";
  const uint64_t address = block;
  const size_t message = bytes.find(std::string(reinterpret_cast<const char*>(&address), 8));
  ASSERT_NE(message, std::string::npos);
  PatchBytes(path, message + 8, uint64_t{1} << 31, 8);
  EXPECT_THROWS_MESSAGE(h5::OpenFile(path), InputError,
                        "latest.h5: the object header of the root group is corrupt: a chunk "
                        "claims 2147483648 bytes (more than 64 MiB)");
  fs::remove_all(dir);
}

// Writes two string attributes: two objects in one global heap collection, "first" the first.
std::string FileWithTwoStringAttributes(const fs::path& dir) {
  const std::string path = (dir / "attrs.h5").string();
  h5::Handle f = h5::CreateFile(path);
  h5::WriteStringAttr(f.id(), "first", "{\"hands\":[2]}");
  h5::WriteStringAttr(f.id(), "second", "second value");
  f.CloseOrThrow(path);
  return path;
}

// Overwrites the first heap object's header with `index` and `size` (16-byte object headers:
// index, reference count, reserved, size; the collection's own header is 16 bytes).
void PatchFirstHeapObject(const std::string& path, uint16_t index, uint64_t size) {
  std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(io)), std::istreambuf_iterator<char>());
  const size_t gcol = bytes.find("GCOL");
  ASSERT_NE(gcol, std::string::npos);
  io.seekp(static_cast<std::streamoff>(gcol + 16));
  io.write(reinterpret_cast<const char*>(&index), 2);
  io.seekp(static_cast<std::streamoff>(gcol + 24));
  io.write(reinterpret_cast<const char*>(&size), 8);
}

// Found by h5_fuzz (docs/reliability.md): HDF5 1.10 loops forever in a global heap collection
// whose first object has index 0 and size 0 (the free space, of no length). refold walks the
// collection before HDF5 does and refuses it; an object that overruns the collection and a
// heap without the attribute's object are refused likewise.
TEST(SequenceFile, AStringAttributeInACorruptGlobalHeapIsAnInputError) {
  const fs::path dir = TempDir("gheap");
  {
    const std::string path = FileWithTwoStringAttributes(dir);
    h5::Handle f = h5::OpenFile(path);
    EXPECT_EQ(h5::ReadStringAttr(f.id(), "first", path), "{\"hands\":[2]}");
    EXPECT_EQ(h5::ReadStringAttr(f.id(), "second", path), "second value");
  }
  const std::vector<std::pair<uint16_t, uint64_t>> patches = {
      {0, 0},           // the loop HDF5 does not leave
      {1, 1ull << 40},  // an object larger than the collection
      {7, 13}};         // the first attribute's object missing (index 1 gone)
  for (const auto& [index, size] : patches) {
    const std::string path = FileWithTwoStringAttributes(dir);
    PatchFirstHeapObject(path, index, size);
    h5::Handle f = h5::OpenFile(path);
    SCOPED_TRACE("index " + std::to_string(index) + " size " + std::to_string(size));
    EXPECT_THROWS_MESSAGE(h5::ReadStringAttr(f.id(), "first", path), InputError,
                          "attrs.h5: attribute first points into a corrupt global heap");
  }
  fs::remove_all(dir);
}

// Found by h5_fuzz: a dataset of 10^13 rows in chunks that were never written takes no bytes
// in the file, and a reader allocated the rows before reading them.
TEST(SequenceFile, ADatasetLargerThanItsFileCanHoldIsAnInputError) {
  const fs::path dir = TempDir("huge");
  const std::string path = (dir / "huge.h5").string();
  {
    h5::Handle f = h5::CreateFile(path);
    const hsize_t dims[2] = {hsize_t{1} << 43, 2}, chunk[2] = {1024, 2};
    h5::Handle space(H5Screate_simple(2, dims, nullptr));
    h5::Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_chunk(dcpl.id(), 2, chunk);
    h5::Handle d(H5Dcreate2(f.id(), "spans", H5T_STD_I32LE, space.id(), H5P_DEFAULT, dcpl.id(),
                            H5P_DEFAULT));
    ASSERT_TRUE(d.valid());
  }
  h5::Handle f = h5::OpenFile(path);
  EXPECT_THROWS_MESSAGE(h5::DatasetDims(f.id(), "spans", path), InputError,
                        "huge.h5: dataset spans declares more values than a file of");
  fs::remove_all(dir);
}

TEST(SequenceFile, AFifoOrADirectoryIsAnInputError) {
  const fs::path dir = TempDir("fifo");
  ASSERT_EQ(mkfifo((dir / "frames.h5").c_str(), 0600), 0);
  EXPECT_THROWS_MESSAGE(ReadSequenceFile((dir / "frames.h5").string()), InputError,
                        "not a regular file (a FIFO, socket or device)");  // must not block
  EXPECT_THROWS_MESSAGE(ReadSequenceFile(dir.string()), InputError,
                        "is a directory, expected a HDF5 file");
  fs::remove_all(dir);
}

TEST(SequenceFile, InconsistentSequenceIsRefused) {
  Sequence s = testing::SyntheticSequence(5, 1);
  s.hands.pop_back();
  fs::path dir = TempDir("inconsistent");
  EXPECT_THROWS_MESSAGE(WriteSequenceFile((dir / "f.h5").string(), s, {}), InputError,
                        "hands has 359 values, expected 360 for 60 frames");
  EXPECT_FALSE(fs::exists(dir / "f.h5"));
  fs::remove_all(dir);
}

TEST(SequenceFile, SameSequenceGivesSameBytes) {
  fs::path dir = TempDir("bytes");
  Sequence s = testing::SyntheticSequence(6, 2);
  WriteSequenceFile((dir / "a.h5").string(), s, {{"x", 1}});
  WriteSequenceFile((dir / "b.h5").string(), s, {{"x", 1}});
  EXPECT_EQ(ReadFileBytes((dir / "a.h5").string()), ReadFileBytes((dir / "b.h5").string()));
  fs::remove_all(dir);
}

TEST(ValidateSequence, FindsBrokenMotionsAndSpans) {
  Sequence s = testing::SyntheticSequence(7, 2);
  Sequence bad = s;
  bad.motions[6 * 3] += 0.01f;  // frame 3, hand 0, x
  auto p = ValidateSequence(bad);
  ASSERT_FALSE(p.empty());
  EXPECT_NE(p[0].find("frame 3 hand 0"), std::string::npos) << p[0];
  bad = s;
  bad.spans[1][0] += 1;
  EXPECT_FALSE(ValidateSequence(bad).empty());
  bad = s;
  bad.positions[100] = std::nanf("");
  EXPECT_FALSE(ValidateSequence(bad).empty());
  bad = s;
  int settle = s.spans[0][1] - 5;
  bad.motions[settle * 6] = 0.001f;
  bad.hands[(settle + 1) * 6] = 0.0f;
  EXPECT_FALSE(ValidateSequence(bad).empty());
}

}  // namespace refold::data
