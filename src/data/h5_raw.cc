#include "data/h5_raw.h"

#include "core/error.h"
#include "data/h5.h"

namespace refold::h5 {

RawLayout RawLayoutOf(hid_t loc, const std::string& what) {
  Handle file(H5Iget_file_id(loc));
  Handle fcpl(H5Fget_create_plist(file.id()));
  size_t offset_size = 0, length_size = 0;
  hsize_t userblock = 0;
  if (H5Pget_sizes(fcpl.id(), &offset_size, &length_size) < 0 ||
      H5Pget_userblock(fcpl.id(), &userblock) < 0 || offset_size > 8 || length_size > 8 ||
      offset_size == 0 || length_size == 0) {
    throw InputError(what + ": cannot read the file's address sizes");
  }
  RawLayout layout;
  layout.offset_size = static_cast<int>(offset_size);
  layout.length_size = static_cast<int>(length_size);
  layout.base = userblock;
  return layout;
}

std::string FilePathOf(hid_t loc, const std::string& what) {
  Handle file(H5Iget_file_id(loc));
  const ssize_t n = H5Fget_name(file.id(), nullptr, 0);
  std::string path(n > 0 ? n : 0, '\0');
  if (n <= 0 || H5Fget_name(file.id(), path.data(), path.size() + 1) < 0) {
    throw InputError(what + ": cannot name the file");
  }
  return path;
}

}  // namespace refold::h5
