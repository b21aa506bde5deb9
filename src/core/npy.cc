#include "core/npy.h"

#include <cstring>
#include <regex>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace refold {
namespace {

// The largest .npy file read (docs/reliability.md); a voxel grid is 32 KiB. The payload must be
// exactly the shape's product times the item size, so the shape can never ask for more.
constexpr uint64_t kMaxNpyBytes = 256ull << 20;

}  // namespace

size_t NpyArray::Count() const {
  size_t n = 1;
  for (size_t s : shape) n *= s;
  return n;
}

static size_t DtypeSize(const std::string& d) { return d == "<f4" ? 4 : 1; }

NpyArray ReadNpy(const std::string& path) {
  const std::string b = ReadInputFile(path, kMaxNpyBytes, ".npy file");
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0) {
    throw InputError(path + ": not a .npy file (bad magic)");
  }
  int major = static_cast<uint8_t>(b[6]);
  size_t header_len, offset;
  if (major == 1) {
    header_len = static_cast<uint8_t>(b[8]) | (static_cast<uint8_t>(b[9]) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) throw InputError(path + ": truncated .npy header");
    uint32_t n;
    std::memcpy(&n, b.data() + 8, 4);
    header_len = n;
    offset = 12;
  } else {
    throw InputError(path + ": unsupported .npy version " + std::to_string(major));
  }
  if (offset + header_len > b.size()) throw InputError(path + ": truncated .npy header");
  std::string h = b.substr(offset, header_len);
  std::smatch m;
  NpyArray a;
  if (!std::regex_search(h, m, std::regex("'descr'\\s*:\\s*'([^']*)'"))) {
    throw InputError(path + ": .npy header lacks 'descr'");
  }
  a.dtype = m[1];
  if (a.dtype == "u1" || a.dtype == "<u1" || a.dtype == "|b1" || a.dtype == "b1") a.dtype = "|u1";
  if (a.dtype != "|u1" && a.dtype != "<f4") {
    throw InputError(path + ": unsupported .npy dtype '" + std::string(m[1]) +
                     "' (need uint8 or little-endian float32)");
  }
  if (std::regex_search(h, m, std::regex("'fortran_order'\\s*:\\s*True"))) {
    throw InputError(path + ": Fortran-order .npy arrays are not supported");
  }
  if (!std::regex_search(h, m, std::regex("'shape'\\s*:\\s*\\(([^)]*)\\)"))) {
    throw InputError(path + ": .npy header lacks 'shape'");
  }
  const std::string dims = m[1];
  if (!std::regex_match(dims, std::regex("\\s*([0-9]+\\s*,\\s*)*([0-9]+\\s*,?\\s*)?"))) {
    throw InputError(path + ": .npy shape (" + dims + ") must be whole numbers >= 0");
  }
  const size_t data_at = offset + header_len;
  const size_t payload = b.size() - data_at;
  // the product is kept at most the payload, so it can neither overflow nor allocate
  size_t want = DtypeSize(a.dtype);
  std::regex num("[0-9]+");
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), num); it != std::sregex_iterator();
       ++it) {
    const std::string d = it->str();
    if (d.size() > 12) {
      throw InputError(path + ": .npy shape (" + dims + ") has a dimension over 10^12");
    }
    const size_t n = std::stoull(d);
    a.shape.push_back(n);
    if (n != 0 && want > payload / n) want = payload + 1;
    else want *= n;
  }
  if (want != payload) {
    throw InputError(path + ": .npy shape (" + dims + ") does not match its " +
                     std::to_string(payload) + " bytes of data (truncated or corrupt)");
  }
  a.bytes.assign(b.begin() + data_at, b.begin() + data_at + want);
  return a;
}

void WriteNpy(const std::string& path, const NpyArray& a) {
  if (a.Count() * DtypeSize(a.dtype) != a.bytes.size()) {
    throw std::invalid_argument("NpyArray: bytes do not match shape and dtype");
  }
  std::ostringstream sh;
  sh << "(";
  for (size_t i = 0; i < a.shape.size(); ++i) sh << a.shape[i] << (a.shape.size() == 1 ? "," : (i + 1 < a.shape.size() ? ", " : ""));
  sh << ")";
  std::string header = "{'descr': '" + a.dtype + "', 'fortran_order': False, 'shape': " + sh.str() + ", }";
  size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header.push_back('\n');
  std::string out = "\x93NUMPY";
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>((header.size() >> 8) & 0xff));
  out += header;
  out.append(reinterpret_cast<const char*>(a.bytes.data()), a.bytes.size());
  AtomicWriteString(path, out);
}

void WriteVoxelsNpy(const std::string& path, const VoxelGrid& grid) {
  WriteNpy(path, NpyArray{"|u1", {kVoxels, kVoxels, kVoxels}, grid.data});
}

VoxelGrid ReadVoxelsNpy(const std::string& path) {
  NpyArray a = ReadNpy(path);
  if (a.dtype != "|u1" || a.shape != std::vector<size_t>{kVoxels, kVoxels, kVoxels}) {
    throw InputError(path + ": expected a uint8 voxel grid of shape (32, 32, 32)");
  }
  VoxelGrid g;
  g.data = a.bytes;
  for (auto& v : g.data) v = v ? 1 : 0;
  return g;
}

}  // namespace refold
