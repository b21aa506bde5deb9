#include "core/output_set.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "core/error.h"

namespace refold {
namespace fs = std::filesystem;
namespace {

// The nearest existing ancestor of `path` (itself if it exists); "." for a relative path whose
// first component is missing.
fs::path ExistingAncestor(const fs::path& path) {
  std::error_code ec;
  fs::path p = path;
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  return p.empty() ? fs::path(".") : p;
}

void SyncPath(const std::string& path, int flags) {
  const int fd = open(path.c_str(), flags);
  if (fd < 0) return;
  fsync(fd);
  close(fd);
}

}  // namespace

void CheckOutputDirectory(const std::string& dir, const std::string& what) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw InputError(what + " " + dir + ": exists and is not a folder");
  }
  const fs::path anchor = ExistingAncestor(dir);
  if (!fs::is_directory(anchor, ec)) {
    throw InputError(what + " " + dir + ": " + anchor.string() + " is not a folder");
  }
  if (access(anchor.c_str(), W_OK) != 0) {
    throw InputError(what + " " + dir + ": folder " + anchor.string() + " is not writable");
  }
}

void OutputSet::CheckTarget(const std::string& target) {
  std::error_code ec;
  if (fs::is_directory(target, ec)) {
    throw InputError("cannot write " + target + ": it is an existing folder");
  }
  const fs::path parent = fs::path(target).parent_path();
  CheckOutputDirectory(parent.empty() ? "." : parent.string(), "cannot write " + target + ":");
}

std::string OutputSet::Stage(const std::string& target) {
  CheckTarget(target);
  std::error_code ec;
  const fs::path parent = fs::path(target).parent_path();
  // one staging folder per existing folder the targets lie under: the renames stay within a
  // filesystem
  const std::string anchor = ExistingAncestor(parent.empty() ? fs::path(".") : parent).string();
  std::string& staging = staging_[anchor];
  if (staging.empty()) {
    static std::atomic<int> counter{0};
    std::ostringstream name;
    name << ".refold-staging." << getpid() << "." << counter++;
    staging = (fs::path(anchor) / name.str()).string();
    if (!fs::create_directory(staging, ec)) {
      const std::string failed = staging;
      staging_.erase(anchor);
      throw InputError("cannot write " + target + ": cannot create " + failed + ": " +
                       ec.message());
    }
  }
  const std::string staged =
      (fs::path(staging) / (std::to_string(files_.size()) + "." +
                            fs::path(target).filename().string()))
          .string();
  files_.emplace_back(staged, target);
  return staged;
}

void OutputSet::Commit() {
  std::error_code ec;
  for (const auto& [staged, target] : files_) {
    if (!fs::exists(staged, ec)) {
      throw InputError("cannot write " + target + ": nothing was written to it");
    }
    SyncPath(staged, O_RDONLY);
  }
  for (const auto& [staged, target] : files_) {
    const fs::path parent = fs::path(target).parent_path();
    if (!parent.empty()) {
      fs::create_directories(parent, ec);
      if (ec) throw InputError("cannot create folder " + parent.string() + ": " + ec.message());
    }
    fs::rename(staged, target, ec);
    if (ec) throw InputError("cannot write " + target + ": " + ec.message());
    SyncPath(parent.empty() ? "." : parent.string(), O_RDONLY | O_DIRECTORY);
  }
  files_.clear();
  for (const auto& [anchor, staging] : staging_) fs::remove_all(staging, ec);
  staging_.clear();
}

OutputSet::~OutputSet() {
  std::error_code ec;
  for (const auto& [anchor, staging] : staging_) fs::remove_all(staging, ec);
}

}  // namespace refold
