#include "data/h5_object_header.h"

#include <cstdint>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>
#include <vector>

#include "core/error.h"
#include "data/h5.h"
#include "data/h5_raw.h"

namespace refold::h5 {
namespace {

[[noreturn]] void Fail(const std::string& what, const std::string& problem) {
  throw InputError(what + ": " + problem);
}

constexpr uint64_t kMaxChunkBytes = uint64_t{64} << 20;
constexpr int kMaxChunks = 4096;
constexpr uint64_t kUndefined = ~uint64_t{0};
constexpr uint16_t kContinuation = 0x10;
constexpr uint16_t kAttribute = 0x0C;

// The file's bytes, read where asked and only inside the file.
class FileBytes {
 public:
  FileBytes(const std::string& path, const std::string& what) : in_(path, std::ios::binary) {
    if (in_) {
      in_.seekg(0, std::ios::end);
      size_ = static_cast<uint64_t>(in_.tellg());
    }
    if (!in_) Fail(what, "cannot read the file");
  }
  uint64_t size() const { return size_; }
  bool Inside(uint64_t at, uint64_t n) const { return at <= size_ && n <= size_ - at; }
  // false when [at, at + n) is not inside the file
  bool Read(uint64_t at, uint64_t n, std::vector<uint8_t>& out) {
    if (!Inside(at, n)) return false;
    out.resize(n);
    in_.seekg(static_cast<std::streamoff>(at));
    in_.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(n));
    return static_cast<bool>(in_);
  }

 private:
  std::ifstream in_;
  uint64_t size_ = 0;
};

// Whether an attribute message's name, datatype and dataspace fit in its `size` bytes. HDF5
// 1.10 decodes the three by the sizes the message states, past its end into freed memory when
// they do not fit (h5_fuzz: a dataspace of 1032 bytes in a 64-byte message).
bool AttributeFits(const uint8_t* m, uint64_t size) {
  if (size < 8) return false;
  const int version = m[0];
  const uint64_t name = LittleEndian(m + 2, 2), type = LittleEndian(m + 4, 2),
                 space = LittleEndian(m + 6, 2);
  auto pad8 = [](uint64_t n) { return (n + 7) / 8 * 8; };
  switch (version) {
    case 1: return 8 + pad8(name) + pad8(type) + pad8(space) <= size;
    case 2: return 8 + name + type + space <= size;
    case 3: return size >= 9 && 9 + name + type + space <= size;
    default: return false;
  }
}

// One chunk of an object header: the messages lie in [begin, end) of the chunk's bytes
// [start, start + size).
struct Chunk {
  uint64_t start, size, begin, end;
  int version;
  bool creation_order;  // version 2: each message carries a 2-byte creation order
};

// Walks the object header at relative address `address` and its continuation chunks.
void WalkObjectHeader(FileBytes& file, const RawLayout& layout, uint64_t address,
                      const std::string& object, const std::string& what) {
  const std::string corrupt = "the object header of " + object + " is corrupt";
  auto chunk_fails = [&](uint64_t at, uint64_t n) {
    if (n > kMaxChunkBytes) {
      Fail(what, corrupt + ": a chunk claims " + std::to_string(n) + " bytes (more than 64 MiB)");
    }
    if (!file.Inside(at, n)) {
      Fail(what, corrupt + ": a chunk of " + std::to_string(n) + " bytes at byte " +
                     std::to_string(at) + " runs past the file's end (" +
                     std::to_string(file.size()) + " bytes)");
    }
  };
  if (address == layout.Undefined() || layout.base > file.size() ||
      address > file.size() - layout.base) {
    Fail(what, corrupt + ": its address lies outside the file");
  }
  const uint64_t at = layout.base + address;
  std::vector<uint8_t> b;
  std::vector<Chunk> todo;
  if (!file.Read(at, 6, b)) Fail(what, corrupt + ": it runs past the file's end");
  if (std::memcmp(b.data(), "OHDR", 4) == 0) {
    if (b[4] != 2) Fail(what, corrupt + ": unknown version " + std::to_string(b[4]));
    const uint8_t flags = b[5];
    const uint64_t p = at + 6 + ((flags & 0x20) ? 16 : 0) + ((flags & 0x10) ? 4 : 0);
    const int size_bytes = 1 << (flags & 3);
    if (!file.Read(p, size_bytes, b)) Fail(what, corrupt + ": it runs past the file's end");
    const uint64_t size = LittleEndian(b.data(), size_bytes);  // the messages, not the checksum
    if (size > kMaxChunkBytes) chunk_fails(p + size_bytes, size);  // before size + 4 can wrap
    chunk_fails(p + size_bytes, size + 4);
    todo.push_back({p + size_bytes, size, 0, size, 2, (flags & 0x04) != 0});
  } else if (b[0] == 1) {
    if (!file.Read(at, 16, b)) Fail(what, corrupt + ": it runs past the file's end");
    const uint64_t size = LittleEndian(b.data() + 8, 4);
    chunk_fails(at + 16, size);
    todo.push_back({at + 16, size, 0, size, 1, false});
  } else {
    Fail(what, corrupt + ": neither version 1 nor 2");
  }

  std::set<uint64_t> seen{todo.front().start};
  for (size_t k = 0; k < todo.size(); ++k) {
    const Chunk c = todo[k];
    if (!file.Read(c.start, c.size, b)) Fail(what, corrupt + ": it runs past the file's end");
    if (c.version == 2 && k > 0 && std::memcmp(b.data(), "OCHK", 4) != 0) {
      Fail(what, corrupt + ": a continuation block lacks its signature");
    }
    const uint64_t header = c.version == 1 ? 8 : (c.creation_order ? 6 : 4);
    // version 2 leaves a gap shorter than a message header at a chunk's end
    for (uint64_t q = c.begin; q < c.end && c.end - q >= header;) {
      const uint16_t type = c.version == 1 ? LittleEndian(&b[q], 2) : b[q];
      const uint64_t size = LittleEndian(&b[q + (c.version == 1 ? 2 : 1)], 2);
      if (size > c.end - q - header) Fail(what, corrupt + ": a message runs past its chunk");
      const bool shared = (b[q + (c.version == 1 ? 4 : 3)] & 0x02) != 0;  // a reference only
      if (type == kAttribute && !shared && !AttributeFits(&b[q + header], size)) {
        Fail(what, corrupt + ": an attribute's parts do not fit in its message");
      }
      if (type == kContinuation) {
        if (size < static_cast<uint64_t>(layout.offset_size + layout.length_size)) {
          Fail(what, corrupt + ": a continuation message is too short");
        }
        const uint64_t offset = LittleEndian(&b[q + header], layout.offset_size);
        const uint64_t length =
            LittleEndian(&b[q + header + layout.offset_size], layout.length_size);
        if (offset == layout.Undefined() || offset > kUndefined - layout.base) {
          Fail(what, corrupt + ": a continuation lies outside the file");
        }
        const uint64_t start = layout.base + offset;
        chunk_fails(start, length);
        if (!seen.insert(start).second) Fail(what, corrupt + ": its continuations form a loop");
        if (todo.size() >= kMaxChunks) Fail(what, corrupt + ": more than 4096 chunks");
        if (c.version == 2 && length < 8) Fail(what, corrupt + ": a continuation block is short");
        // version 2 blocks: "OCHK", the messages, a 4-byte checksum
        if (c.version == 2) {
          todo.push_back({start, length, 4, length - 4, 2, c.creation_order});
        } else {
          todo.push_back({start, length, 0, length, 1, false});
        }
      }
      q += header + size;
    }
  }
}

}  // namespace

void CheckRootObjectHeader(const std::string& path) {
  FileBytes file(path, path);
  const std::string bad = "its superblock is corrupt";
  // HDF5 looks for the signature at 0, 512, 1024, 2048, ...
  static const uint8_t kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> b;
  uint64_t at = 0;
  while (true) {
    if (!file.Read(at, 8, b)) return;  // no signature: not HDF5, H5Fis_hdf5 says so
    if (std::memcmp(b.data(), kSignature, 8) == 0) break;
    at = at == 0 ? 512 : 2 * at;
  }
  if (!file.Read(at, 16, b)) Fail(path, bad);
  const int version = b[8];
  RawLayout layout;
  uint64_t fields = 0;
  int before_root = 0;  // address fields between the first and the root's object header
  if (version <= 1) {
    layout.offset_size = b[13];
    layout.length_size = b[14];
    fields = at + (version == 0 ? 24 : 28);
    before_root = 5;  // base, free space, end of file, driver, the root entry's name offset
  } else if (version <= 3) {
    layout.offset_size = b[9];
    layout.length_size = b[10];
    fields = at + 12;
    before_root = 3;  // base, superblock extension, end of file
  } else {
    Fail(path, bad + ": unknown version " + std::to_string(version));
  }
  for (int size : {layout.offset_size, layout.length_size}) {
    if (size != 2 && size != 4 && size != 8) Fail(path, bad + ": field sizes");
  }
  const int o = layout.offset_size;
  if (!file.Read(fields, static_cast<uint64_t>(o) * (before_root + 1), b)) Fail(path, bad);
  layout.base = LittleEndian(b.data(), o);
  const uint64_t root = LittleEndian(b.data() + o * before_root, o);
  // a truncated file: HDF5 refuses it before reading any object header
  const uint64_t end = LittleEndian(b.data() + 2 * o, o);
  if (end != layout.Undefined() && layout.base <= file.size() &&
      end > file.size() - layout.base) {
    Fail(path, "cannot open as HDF5 (truncated: " + std::to_string(file.size()) + " of " +
                   std::to_string(layout.base + end) + " bytes)");
  }
  WalkObjectHeader(file, layout, root, "the root group", path);
}

void CheckObjectHeader(hid_t loc, const std::string& name, const std::string& what) {
  Quiet();
#if H5_VERSION_GE(1, 12, 0)
  H5L_info1_t info;
  if (H5Lget_info1(loc, name.c_str(), &info, H5P_DEFAULT) < 0) return;  // the open says why
#else
  H5L_info_t info;
  if (H5Lget_info(loc, name.c_str(), &info, H5P_DEFAULT) < 0) return;
#endif
  if (info.type != H5L_TYPE_HARD) return;
  const RawLayout layout = RawLayoutOf(loc, what);
  FileBytes file(FilePathOf(loc, what), what);
  WalkObjectHeader(file, layout, info.u.address, name, what);
}

}  // namespace refold::h5
