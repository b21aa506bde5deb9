#pragma once
// Crash-safe writes: every output goes to a temporary file beside its target and is renamed into
// place once complete, so an interrupted run never leaves a half-written file.

#include <functional>
#include <string>

namespace refold {

/// A unique temporary name beside `path` (same directory, so rename is atomic).
std::string TempPathFor(const std::string& path);

/// Calls `write(temp_path)`, then renames temp_path to `path`. On any exception the temporary
/// file is removed and the exception rethrown; `path` is untouched. Throws InputError when the
/// directory of `path` does not exist or is not writable.
void AtomicWrite(const std::string& path, const std::function<void(const std::string&)>& write);

/// Writes `bytes` to `path` atomically.
void AtomicWriteString(const std::string& path, const std::string& bytes);

/// Reads a whole file; throws InputError naming the file when it cannot be read.
std::string ReadFileBytes(const std::string& path);

/// Creates `dir` (and parents) if missing; throws InputError when that fails.
void EnsureDirectory(const std::string& dir);

/// Creates the directory that will hold `path` (a file or a report prefix) if missing, so a
/// long job finds out before it starts, not when it writes; InputError when that fails.
void EnsureParentDirectory(const std::string& path);

}  // namespace refold
