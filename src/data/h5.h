#pragma once
// Thin RAII wrappers over the HDF5 C API used by the data module. Errors become InputError
// naming the file and the object (HDF5's own error stack printing is switched off).

#include <hdf5.h>

#include <string>
#include <vector>

namespace refold::h5 {

/// HDF5's own exit handler is switched off when this library loads: after a close that failed
/// (a full disk) the library keeps a half-freed file that its exit handler would close again
/// and crash on; the operating system frees everything at exit anyway.
///
/// Switches off HDF5's automatic error printing for the calling thread (error stacks are
/// per-thread in thread-safe builds). Called by every function here.
void Quiet();

/// An owned HDF5 identifier (file, group, dataset, dataspace, property list, attribute, type).
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Close(); }
  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Closes the object; a failure is ignored (destructors, error paths).
  void Close();
  /// Closes the object and throws InputError "`what`: cannot write (disk full?)" when HDF5
  /// cannot (a file whose last data does not reach the disk).
  void CloseOrThrow(const std::string& what);

 private:
  hid_t id_ = -1;
};

/// Opens an existing file read-only; throws InputError naming `path` when it is missing or is
/// not a readable HDF5 file (e.g. truncated).
Handle OpenFile(const std::string& path);
/// Creates (truncates) a file for writing.
Handle CreateFile(const std::string& path);

bool Exists(hid_t loc, const std::string& name);
Handle OpenGroup(hid_t loc, const std::string& name, const std::string& what);
/// Creates a group (and missing parents) without modification times (reproducible bytes).
Handle CreateGroup(hid_t loc, const std::string& name);
/// Names of the links in a group, sorted.
std::vector<std::string> ListGroup(hid_t group);

/// Dimensions of dataset `name` under `loc`; throws InputError naming `what` if it is missing.
std::vector<hsize_t> DatasetDims(hid_t loc, const std::string& name, const std::string& what);

/// Writes a dataset of native type `mem_type` stored as `file_type`. `chunk` (optional, same rank)
/// turns on chunking with shuffle + deflate level `deflate`.
void WriteDataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                  const std::vector<hsize_t>& dims, const void* data,
                  const std::vector<hsize_t>& chunk = {}, int deflate = 4);
/// Reads a whole dataset converting to `mem_type`; checks the element count is `expected`.
void ReadDataset(hid_t loc, const std::string& name, hid_t mem_type, size_t expected, void* out,
                 const std::string& what);
/// Reads the hyperslab [start, start + count) along dimension 0 (all of the other dimensions).
void ReadRows(hid_t loc, const std::string& name, hid_t mem_type, hsize_t start, hsize_t count,
              void* out, const std::string& what);

/// Before H5Aread: the attribute holds one value and stores at least its datatype's bytes
/// (HDF5 1.10 copies the datatype's size out of a shorter, corrupt attribute message; found by
/// h5_fuzz). Throws InputError("<what>: attribute <name> …").
void CheckScalarAttr(hid_t attr, const std::string& name, const std::string& what);

void WriteStringAttr(hid_t loc, const std::string& name, const std::string& value);
std::string ReadStringAttr(hid_t loc, const std::string& name, const std::string& what);
bool HasAttr(hid_t loc, const std::string& name);
void WriteIntAttr(hid_t loc, const std::string& name, long long value);
long long ReadIntAttr(hid_t loc, const std::string& name, const std::string& what);

}  // namespace refold::h5
