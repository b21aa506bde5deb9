#include "core/input_file.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/error.h"

namespace refold {

std::string ByteSizeText(uint64_t bytes) {
  const char* units[] = {"GiB", "MiB", "KiB"};
  const uint64_t sizes[] = {1ull << 30, 1ull << 20, 1ull << 10};
  for (int i = 0; i < 3; ++i) {
    if (bytes >= sizes[i] && bytes % sizes[i] == 0) {
      return std::to_string(bytes / sizes[i]) + " " + units[i];
    }
  }
  return std::to_string(bytes) + " bytes";
}

uint64_t CheckRegularFile(const std::string& path, uint64_t max_bytes, const std::string& what) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    throw InputError("cannot read " + path + ": " + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": is a directory, expected a " + what);
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path + ": not a regular file (a FIFO, socket or device), expected a " + what);
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes) {
    throw InputError(path + ": " + std::to_string(size) + " bytes, more than the " +
                     ByteSizeText(max_bytes) + " a " + what + " may have");
  }
  return size;
}

std::string ReadInputFile(const std::string& path, uint64_t max_bytes, const std::string& what) {
  const uint64_t size = CheckRegularFile(path, max_bytes, what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path + ": " + std::strerror(errno));
  std::string bytes(static_cast<size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  bytes.resize(static_cast<size_t>(in.gcount()));
  if (in.bad()) throw InputError("cannot read " + path + ": read error");
  return bytes;
}

}  // namespace refold
