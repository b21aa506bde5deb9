#include "core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace refold {
namespace fs = std::filesystem;

std::string TempPathFor(const std::string& path) {
  static std::atomic<int> counter{0};
  fs::path p(path);
  std::ostringstream s;
  s << "." << p.filename().string() << ".tmp." << getpid() << "." << counter++;
  return (p.parent_path() / s.str()).string();
}

void AtomicWrite(const std::string& path, const std::function<void(const std::string&)>& write) {
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw InputError("cannot write " + path + ": directory " + dir.string() + " does not exist");
  }
  if (fs::is_directory(path, ec)) {
    throw InputError("cannot write " + path + ": it is an existing folder");
  }
  if (access(dir.c_str(), W_OK) != 0) {
    throw InputError("cannot write " + path + ": directory " + dir.string() + " is not writable");
  }
  std::string tmp = TempPathFor(path);
  try {
    write(tmp);
    fs::rename(tmp, path);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
}

void AtomicWriteString(const std::string& path, const std::string& bytes) {
  AtomicWrite(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw InputError("cannot write " + path + ": " + std::strerror(errno));
  });
}

std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void EnsureDirectory(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError("cannot create directory " + dir + ": " + ec.message());
  }
  if (access(dir.c_str(), W_OK) != 0) throw InputError("directory " + dir + " is not writable");
}

void EnsureParentDirectory(const std::string& path) {
  const fs::path dir = fs::path(path).parent_path();
  EnsureDirectory(dir.empty() ? "." : dir.string());
}

}  // namespace refold
