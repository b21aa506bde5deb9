#pragma once
// A command's output files as one set: all of them or none. Each file is written into a staging
// folder beside its target (same filesystem, so the final renames cannot fail for lack of space);
// Commit() flushes every staged file to disk and renames it into place. A set destroyed without
// Commit() (an exception on the way) removes what it staged and leaves the targets untouched, and
// no output folder is created before Commit().
//
//   OutputSet out;
//   WriteGridMeshPly(out.Stage(dir + "/final.ply"), mesh);
//   WritePng(out.Stage(dir + "/final.png"), image);
//   out.Commit();

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace refold {

class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();

  /// The path to write `target` to now. InputError as CheckTarget.
  std::string Stage(const std::string& target);

  /// Checks, without creating anything, that `target` can be staged: InputError when it is an
  /// existing folder, or when no existing folder above it is writable.
  static void CheckTarget(const std::string& target);

  /// Creates the targets' missing folders and moves every staged file into place (fsync
  /// first). InputError naming the file when one cannot be moved.
  void Commit();

 private:
  // existing folder above the targets -> the staging folder created in it
  std::map<std::string, std::string> staging_;
  std::vector<std::pair<std::string, std::string>> files_;  // (staged, target)
};

/// Checks, without creating anything, that `dir` can become an output folder: it is a folder
/// or absent, and the nearest existing folder above it is writable. InputError otherwise.
void CheckOutputDirectory(const std::string& dir, const std::string& what);

}  // namespace refold
