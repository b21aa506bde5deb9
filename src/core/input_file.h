#pragma once
// The first check of every reader: the path names a regular file no larger than the reader
// accepts. It is checked with stat before the file is opened, so a FIFO never blocks, a device
// such as /dev/zero is never read without end, and a directory gives one line, not a library
// error. Messages name the file as the caller passed it.

#include <cstdint>
#include <string>

namespace refold {

/// Throws InputError naming `path` unless it is a regular file (symlinks followed) of at most
/// `max_bytes`; `what` names the kind of file in the size message ("PLY file"). Returns the size.
uint64_t CheckRegularFile(const std::string& path, uint64_t max_bytes, const std::string& what);

/// CheckRegularFile, then reads the whole file (at most `max_bytes`, even if it grows meanwhile).
std::string ReadInputFile(const std::string& path, uint64_t max_bytes, const std::string& what);

/// "1 GiB", "512 MiB", "64 KiB" or "N bytes": sizes in messages and docs.
std::string ByteSizeText(uint64_t bytes);

}  // namespace refold
