#include "core/npy.h"

#include <cstring>
#include <regex>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace refold {

size_t NpyArray::Count() const {
  size_t n = 1;
  for (size_t s : shape) n *= s;
  return n;
}

static size_t DtypeSize(const std::string& d) { return d == "<f4" ? 4 : 1; }

NpyArray ReadNpy(const std::string& path) {
  const std::string b = ReadFileBytes(path);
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
  std::string dims = m[1];
  std::regex num("[0-9]+");
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), num); it != std::sregex_iterator();
       ++it) {
    a.shape.push_back(std::stoul(it->str()));
  }
  size_t want = a.Count() * DtypeSize(a.dtype);
  size_t data_at = offset + header_len;
  if (b.size() - data_at < want) {
    throw InputError(path + ": .npy data is truncated (" + std::to_string(b.size() - data_at) +
                     " of " + std::to_string(want) + " bytes)");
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
