#pragma once
// Shared by the harnesses: the readers take paths, so each input is written to a file first,
// and the exceptions a reader may throw for bad input are told from the ones it may not.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

#include "core/error.h"

namespace refold::fuzz {

/// A file of this process in /dev/shm (or /tmp), rewritten for every input.
inline std::string ScratchPath(const std::string& name) {
  static const std::string dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  return dir + "/refold-fuzz-" + std::to_string(getpid()) + "-" + name;
}

inline std::string WriteScratch(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = ScratchPath(name);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Runs `read`; the errors of the contract (InputError, std::invalid_argument) are the reader's
/// answer to bad input; anything else escaping is a finding and aborts with its message.
template <typename F>
void ExpectOnlyInputErrors(F read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unexpected exception: %s\n", e.what());
    std::abort();
  }
}

/// Splits `data` into parts, each prefixed by a 4-byte little-endian length (the last part takes
/// the rest): the container of the harnesses that read several files at once.
class Parts {
 public:
  Parts(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  std::string Next() {
    if (pos_ + 4 > size_) return Rest();
    uint32_t n = static_cast<uint32_t>(data_[pos_]) | (static_cast<uint32_t>(data_[pos_ + 1]) << 8) |
                 (static_cast<uint32_t>(data_[pos_ + 2]) << 16) |
                 (static_cast<uint32_t>(data_[pos_ + 3]) << 24);
    pos_ += 4;
    const size_t take = std::min<size_t>(n, size_ - pos_);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), take);
    pos_ += take;
    return s;
  }
  std::string Rest() {
    std::string s(reinterpret_cast<const char*>(data_ + pos_), size_ - pos_);
    pos_ = size_;
    return s;
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

inline std::string WriteScratch(const std::string& name, const std::string& bytes) {
  return WriteScratch(name, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace refold::fuzz
