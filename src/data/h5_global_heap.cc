#include "data/h5_global_heap.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <vector>

#include "core/error.h"
#include "data/h5.h"
#include "data/h5_raw.h"

namespace refold::h5 {
namespace {

[[noreturn]] void Fail(const std::string& what, const std::string& problem) {
  throw InputError(what + ": " + problem);
}

constexpr char kDescriptorTag[] = "refold: variable-length descriptor";
constexpr uint64_t kMaxCollectionBytes = uint64_t{256} << 20;

// A soft conversion from a variable-length string to an opaque type tagged kDescriptorTag that
// leaves the bytes as they are: H5Aread hands a conversion the attribute's data in its file
// form, so reading into that opaque type gives the descriptor (length, heap collection address,
// object index) without touching the heap.
herr_t KeepFileForm(hid_t src, hid_t dst, H5T_cdata_t* cdata, size_t, size_t, size_t, void*,
                    void*, hid_t) {
  if (cdata->command != H5T_CONV_INIT) return 0;  // CONV: the bytes stay; FREE: nothing held
  cdata->need_bkg = H5T_BKG_NO;
  // the file form's size (4 + address + 4 bytes) must be the opaque type's, or the bytes that
  // H5Aread copies out would not be the descriptor
  if (H5Tis_variable_str(src) <= 0 || H5Tget_class(dst) != H5T_OPAQUE ||
      H5Tget_size(src) != H5Tget_size(dst)) {
    return -1;
  }
  char* tag = H5Tget_tag(dst);
  const bool ours = tag != nullptr && std::strcmp(tag, kDescriptorTag) == 0;
  H5free_memory(tag);
  return ours ? 0 : -1;
}

void RegisterKeepFileForm() {
  static const bool done = [] {
    Handle src(H5Tcopy(H5T_C_S1));
    H5Tset_size(src.id(), H5T_VARIABLE);
    Handle dst(H5Tcreate(H5T_OPAQUE, 1));
    H5Tregister(H5T_PERS_SOFT, "refold_keep_file_form", src.id(), dst.id(), KeepFileForm);
    return true;
  }();
  (void)done;
}

}  // namespace

std::string ReadVlenStringFromHeap(hid_t loc, hid_t attr, const std::string& name,
                                   const std::string& what) {
  Quiet();
  RegisterKeepFileForm();
  const std::string bad = "attribute " + name + " points into a corrupt global heap";
  const RawLayout layout = RawLayoutOf(loc, what);
  const size_t sizeof_addr = layout.offset_size, sizeof_size = layout.length_size;
  const uint64_t userblock = layout.base;
  CheckScalarAttr(attr, name, what);

  // the descriptor: sequence length (4 bytes), collection address, object index (4 bytes)
  const size_t descriptor_size = 4 + sizeof_addr + 4;
  if (H5Aget_storage_size(attr) < descriptor_size) {  // H5Aread would copy past what is stored
    Fail(what, "attribute " + name + " stores " + std::to_string(H5Aget_storage_size(attr)) +
                   " bytes, a variable-length string " + std::to_string(descriptor_size) +
                   " (corrupt)");
  }
  Handle opaque(H5Tcreate(H5T_OPAQUE, descriptor_size));
  H5Tset_tag(opaque.id(), kDescriptorTag);
  std::vector<uint8_t> d(descriptor_size);
  if (H5Aread(attr, opaque.id(), d.data()) < 0) Fail(what, "cannot read attribute " + name);
  const uint64_t length = LittleEndian(d.data(), 4);
  const uint64_t address = LittleEndian(d.data() + 4, sizeof_addr);
  const uint64_t index = LittleEndian(d.data() + 4 + sizeof_addr, 4);
  if (length == 0) return "";  // an empty string has no heap object

  std::ifstream in(FilePathOf(loc, what), std::ios::binary | std::ios::ate);
  const uint64_t file_size = in ? static_cast<uint64_t>(in.tellg()) : 0;
  const uint64_t header_size = 8 + sizeof_size;  // "GCOL", version, 3 reserved, size
  const uint64_t start = userblock + address;
  if (!in || file_size < header_size || address > file_size - header_size ||
      start > file_size - header_size) {
    Fail(what, bad);
  }
  std::vector<uint8_t> header(header_size);
  in.seekg(static_cast<std::streamoff>(start));
  in.read(reinterpret_cast<char*>(header.data()), header_size);
  const uint64_t collection_size = LittleEndian(header.data() + 8, sizeof_size);
  if (!in || std::memcmp(header.data(), "GCOL", 4) != 0 || header[4] != 1 ||
      collection_size < header_size || collection_size > file_size - start) {
    Fail(what, bad);
  }
  // refold's attributes are JSON of a few kB; HDF5 would read a collection of any size whole
  if (collection_size > kMaxCollectionBytes) {
    Fail(what, "attribute " + name + " lies in a global heap collection of " +
                   std::to_string(collection_size) + " bytes (more than 256 MiB)");
  }
  std::vector<uint8_t> heap(header);  // the header already read, then the objects after it
  heap.resize(collection_size);
  in.read(reinterpret_cast<char*>(heap.data() + header_size), collection_size - header_size);
  if (!in) Fail(what, bad);

  // HDF5's walk (H5HG__cache_heap_deserialize): objects of index, reference count, reserved,
  // size and data padded to 8 bytes; index 0 is the free space, whose size includes its header;
  // a tail too short for an object header is free space too. Each step must advance and stay
  // inside the collection, or HDF5 would loop or read past it.
  const uint64_t object_header = 8 + sizeof_size;
  uint64_t found_size = 0, found_at = 0;
  bool found = false;
  for (uint64_t p = header_size; p < collection_size;) {
    if (collection_size - p < object_header) break;
    const uint64_t i = LittleEndian(heap.data() + p, 2);
    const uint64_t size = LittleEndian(heap.data() + p + 8, sizeof_size);
    if (i > 0 && size > collection_size) Fail(what, bad);
    const uint64_t need = i > 0 ? object_header + (size + 7) / 8 * 8 : size;
    if (need == 0 || need > collection_size - p) Fail(what, bad);
    if (i == index) {
      found = true;
      found_size = size;
      found_at = p + object_header;
    }
    p += need;
  }
  if (index == 0 || !found || found_size < length) Fail(what, bad);
  // the string's bytes, as HDF5 would copy them out (a string ends at its first NUL)
  const char* text = reinterpret_cast<const char*>(heap.data() + found_at);
  return std::string(text, strnlen(text, length));
}

}  // namespace refold::h5
