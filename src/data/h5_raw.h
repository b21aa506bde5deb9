// What refold's own readers of HDF5 structures (data/h5_global_heap.h, data/h5_object_header.h)
// share: the open file's field sizes and base address, its path, and little-endian fields.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace refold::h5 {

// The superblock's field sizes (bytes) and the base that file addresses count from.
struct RawLayout {
  int offset_size = 8;
  int length_size = 8;
  uint64_t base = 0;
  // the undefined address: all bits set in offset_size bytes
  uint64_t Undefined() const {
    return offset_size >= 8 ? ~uint64_t{0} : (uint64_t{1} << (8 * offset_size)) - 1;
  }
};

// The layout of the file that `loc` (any id in it) belongs to, from HDF5's creation properties.
// Throws InputError("<what>: cannot read the file's address sizes") for sizes outside 1-8.
RawLayout RawLayoutOf(hid_t loc, const std::string& what);

// The path HDF5 opened the file of `loc` by. Throws InputError("<what>: cannot name the file").
std::string FilePathOf(hid_t loc, const std::string& what);

// The unsigned little-endian number in the `bytes` bytes at `p` (at most 8).
inline uint64_t LittleEndian(const uint8_t* p, size_t bytes) {
  uint64_t v = 0;
  for (size_t i = bytes; i-- > 0;) v = (v << 8) | p[i];
  return v;
}

}  // namespace refold::h5
