#include "data/h5.h"

#include <algorithm>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "core/input_file.h"
#include "data/h5_global_heap.h"
#include "data/h5_object_header.h"

namespace refold::h5 {
namespace {

[[noreturn]] void Fail(const std::string& what, const std::string& problem) {
  throw InputError(what + ": " + problem);
}

// Property list for datasets and groups with modification-time tracking off: without it, two
// runs of the same generation would differ in their bytes.
Handle NoTimesDcpl() {
  Handle p(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_obj_track_times(p.id(), false);
  return p;
}

// Runs before main, before any HDF5 call (H5dont_atexit must precede the library's start).
const bool kNoExitHandler = (H5dont_atexit(), true);

// H5*close for the type of `id`; negative when HDF5 fails.
herr_t CloseId(hid_t id) {
  switch (H5Iget_type(id)) {
    case H5I_FILE: return H5Fclose(id);
    case H5I_GROUP: return H5Gclose(id);
    case H5I_DATASET: return H5Dclose(id);
    case H5I_DATASPACE: return H5Sclose(id);
    case H5I_ATTR: return H5Aclose(id);
    case H5I_DATATYPE: return H5Tclose(id);
    case H5I_GENPROP_LST: return H5Pclose(id);
    default: return 0;
  }
}

}  // namespace

void Quiet() {
  thread_local bool done = false;
  if (!done) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    done = true;
  }
}

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    Close();
    id_ = o.id_;
    o.id_ = -1;
  }
  return *this;
}

void Handle::Close() {
  if (id_ < 0) return;
  // a failed close is not retried: HDF5 may already have freed part of the object
  CloseId(id_);
  id_ = -1;
}

void Handle::CloseOrThrow(const std::string& what) {
  if (id_ < 0) return;
  Quiet();
  const herr_t r = CloseId(id_);
  id_ = -1;
  if (r < 0) throw InputError(what + ": cannot write (disk full?)");
}

Handle OpenFile(const std::string& path) {
  Quiet();
  // before HDF5 opens it: a FIFO would block, a directory give HDF5's own error
  CheckRegularFile(path, std::numeric_limits<uint64_t>::max(), "HDF5 file");
  htri_t is = H5Fis_hdf5(path.c_str());
  if (is <= 0) {
    Fail(path, is == 0 ? "not an HDF5 file (corrupt or truncated?)"
                       : "cannot open (missing or unreadable)");
  }
  CheckRootObjectHeader(path);  // H5Fopen allocates what a corrupt root header claims
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!f.valid()) Fail(path, "cannot open as HDF5 (corrupt or truncated?)");
  return f;
}

Handle CreateFile(const std::string& path) {
  Quiet();
  Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
  if (!f.valid()) Fail(path, "cannot create HDF5 file");
  return f;
}

bool Exists(hid_t loc, const std::string& name) {
  Quiet();
  // check each path component so a missing parent is not an error
  std::string prefix;
  size_t pos = 0;
  while (pos <= name.size()) {
    size_t next = name.find('/', pos);
    if (next == std::string::npos) next = name.size();
    std::string part = name.substr(pos, next - pos);
    if (!part.empty()) {
      prefix += (prefix.empty() && name[0] != '/' ? "" : "/") + part;
      if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    pos = next + 1;
  }
  return true;
}

Handle OpenGroup(hid_t loc, const std::string& name, const std::string& what) {
  Quiet();
  if (!Exists(loc, name)) Fail(what, "missing group " + name);
  CheckObjectHeader(loc, name, what);
  Handle g(H5Gopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!g.valid()) Fail(what, "cannot open group " + name);
  return g;
}

Handle CreateGroup(hid_t loc, const std::string& name) {
  Quiet();
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  Handle gcpl(H5Pcreate(H5P_GROUP_CREATE));
  H5Pset_obj_track_times(gcpl.id(), false);
  Handle g(H5Gcreate2(loc, name.c_str(), lcpl.id(), gcpl.id(), H5P_DEFAULT));
  if (!g.valid()) throw InputError("cannot create HDF5 group " + name);
  return g;
}

std::vector<std::string> ListGroup(hid_t group) {
  Quiet();
  std::vector<std::string> names;
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) return names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    ssize_t n = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0,
                                   H5P_DEFAULT);
    if (n < 0) continue;
    std::string s(static_cast<size_t>(n) + 1, '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, s.data(), s.size(),
                       H5P_DEFAULT);
    s.resize(static_cast<size_t>(n));
    names.push_back(s);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<hsize_t> DatasetDims(hid_t loc, const std::string& name, const std::string& what) {
  Quiet();
  if (!Exists(loc, name)) Fail(what, "missing dataset " + name);
  CheckObjectHeader(loc, name, what);
  Handle d(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!d.valid()) Fail(what, "cannot open dataset " + name);
  Handle s(H5Dget_space(d.id()));
  int rank = H5Sget_simple_extent_ndims(s.id());
  if (rank < 0) Fail(what, "bad dataspace of " + name);
  std::vector<hsize_t> dims(static_cast<size_t>(rank));
  H5Sget_simple_extent_dims(s.id(), dims.data(), nullptr);
  // Chunks never written cost no bytes, so a tiny file can declare 10^13 values, which the
  // readers would allocate before reading. Deflate packs at most ~1032:1, so more than 1100
  // bytes of values per byte of file (plus 1 MiB) is not data.
  Handle type(H5Dget_type(d.id()));
  Handle file(H5Iget_file_id(loc));
  hsize_t file_bytes = 0;
  H5Fget_filesize(file.id(), &file_bytes);
  const long double bytes = std::accumulate(dims.begin(), dims.end(), static_cast<long double>(
                                                std::max<size_t>(H5Tget_size(type.id()), 1)),
                                            std::multiplies<long double>());
  if (bytes > 1100.0L * file_bytes + (1 << 20)) {
    Fail(what, "dataset " + name + " declares more values than a file of " +
                   std::to_string(file_bytes) + " bytes can hold");
  }
  return dims;
}

void WriteDataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                  const std::vector<hsize_t>& dims, const void* data,
                  const std::vector<hsize_t>& chunk, int deflate) {
  Quiet();
  Handle dcpl = NoTimesDcpl();
  bool chunked = !chunk.empty() && !dims.empty() && dims[0] > 0;
  std::vector<hsize_t> maxdims = dims;
  if (chunked) {
    maxdims[0] = H5S_UNLIMITED;  // frames can be appended
    H5Pset_chunk(dcpl.id(), static_cast<int>(chunk.size()), chunk.data());
    H5Pset_shuffle(dcpl.id());
    H5Pset_deflate(dcpl.id(), static_cast<unsigned>(deflate));
  }
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(),
                                chunked ? maxdims.data() : nullptr));
  Handle d(H5Dcreate2(loc, name.c_str(), file_type, space.id(), H5P_DEFAULT, dcpl.id(),
                      H5P_DEFAULT));
  if (!d.valid()) throw InputError("cannot create HDF5 dataset " + name);
  size_t n = 1;
  for (hsize_t x : dims) n *= x;
  if (n > 0 && H5Dwrite(d.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    throw InputError("cannot write HDF5 dataset " + name);
  }
}

void ReadDataset(hid_t loc, const std::string& name, hid_t mem_type, size_t expected, void* out,
                 const std::string& what) {
  std::vector<hsize_t> dims = DatasetDims(loc, name, what);
  size_t n = 1;
  for (hsize_t x : dims) n *= x;
  if (n != expected) {
    Fail(what, name + " has " + std::to_string(n) + " values, expected " +
                   std::to_string(expected));
  }
  if (n == 0) return;
  Handle d(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (H5Dread(d.id(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    Fail(what, "cannot read " + name + " (corrupt data?)");
  }
}

void ReadRows(hid_t loc, const std::string& name, hid_t mem_type, hsize_t start, hsize_t count,
              void* out, const std::string& what) {
  std::vector<hsize_t> dims = DatasetDims(loc, name, what);
  if (dims.empty() || start + count > dims[0]) {
    Fail(what, "rows [" + std::to_string(start) + ", " + std::to_string(start + count) +
                   ") of " + name + " are out of range");
  }
  if (count == 0) return;
  Handle d(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  Handle fspace(H5Dget_space(d.id()));
  std::vector<hsize_t> off(dims.size(), 0), cnt = dims;
  off[0] = start;
  cnt[0] = count;
  H5Sselect_hyperslab(fspace.id(), H5S_SELECT_SET, off.data(), nullptr, cnt.data(), nullptr);
  Handle mspace(H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr));
  if (H5Dread(d.id(), mem_type, mspace.id(), fspace.id(), H5P_DEFAULT, out) < 0) {
    Fail(what, "cannot read " + name + " (corrupt data?)");
  }
}

void WriteStringAttr(hid_t loc, const std::string& name, const std::string& value) {
  Quiet();
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.id(), H5T_VARIABLE);
  H5Tset_cset(type.id(), H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR));
  Handle a(H5Acreate2(loc, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT));
  const char* p = value.c_str();
  if (!a.valid() || H5Awrite(a.id(), type.id(), &p) < 0) {
    throw InputError("cannot write HDF5 attribute " + name);
  }
}

bool HasAttr(hid_t loc, const std::string& name) {
  Quiet();
  return H5Aexists(loc, name.c_str()) > 0;
}

void CheckScalarAttr(hid_t attr, const std::string& name, const std::string& what) {
  Handle space(H5Aget_space(attr));
  if (H5Sget_simple_extent_npoints(space.id()) != 1) {
    Fail(what, "attribute " + name + " is not a single value");
  }
  Handle type(H5Aget_type(attr));
  const size_t need = H5Tget_size(type.id());
  const hsize_t stored = H5Aget_storage_size(attr);
  if (need == 0 || stored < need) {
    Fail(what, "attribute " + name + " stores " + std::to_string(stored) + " bytes, its type " +
                   std::to_string(need) + " (corrupt)");
  }
}

// The longest fixed-length string attribute read (refold's own attributes are variable-length).
constexpr size_t kMaxFixedStringBytes = size_t{1} << 20;

std::string ReadStringAttr(hid_t loc, const std::string& name, const std::string& what) {
  Quiet();
  if (!HasAttr(loc, name)) Fail(what, "missing attribute " + name);
  Handle a(H5Aopen(loc, name.c_str(), H5P_DEFAULT));
  if (!a.valid()) Fail(what, "cannot open attribute " + name);
  Handle ftype(H5Aget_type(a.id()));
  if (H5Tget_class(ftype.id()) != H5T_STRING) Fail(what, "attribute " + name + " is not a string");
  // variable-length strings (what refold writes) are read from the heap by refold itself, so
  // that no corrupt heap or datatype reaches HDF5's conversion (data/h5_global_heap.h, which
  // checks the attribute with CheckScalarAttr too)
  if (H5Tis_variable_str(ftype.id()) > 0) return ReadVlenStringFromHeap(loc, a.id(), name, what);
  CheckScalarAttr(a.id(), name, what);
  size_t n = H5Tget_size(ftype.id());
  // refold writes variable-length strings; a fixed-length one is read only up to a bound, so
  // that a corrupt datatype's size is not allocated
  if (n > kMaxFixedStringBytes) {
    Fail(what, "attribute " + name + " declares a fixed-length string of " + std::to_string(n) +
                   " bytes (more than 1 MiB)");
  }
  std::string s(n, '\0');
  if (H5Aread(a.id(), ftype.id(), s.data()) < 0) Fail(what, "cannot read attribute " + name);
  s.resize(std::strlen(s.c_str()));
  return s;
}

void WriteIntAttr(hid_t loc, const std::string& name, long long value) {
  Quiet();
  Handle space(H5Screate(H5S_SCALAR));
  Handle a(H5Acreate2(loc, name.c_str(), H5T_STD_I64LE, space.id(), H5P_DEFAULT, H5P_DEFAULT));
  if (!a.valid() || H5Awrite(a.id(), H5T_NATIVE_LLONG, &value) < 0) {
    throw InputError("cannot write HDF5 attribute " + name);
  }
}

long long ReadIntAttr(hid_t loc, const std::string& name, const std::string& what) {
  Quiet();
  if (!HasAttr(loc, name)) Fail(what, "missing attribute " + name);
  Handle a(H5Aopen(loc, name.c_str(), H5P_DEFAULT));
  if (!a.valid()) Fail(what, "cannot open attribute " + name);
  CheckScalarAttr(a.id(), name, what);
  long long v = 0;
  if (H5Aread(a.id(), H5T_NATIVE_LLONG, &v) < 0) Fail(what, "cannot read attribute " + name);
  return v;
}

}  // namespace refold::h5
