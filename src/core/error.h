#pragma once
// Error types shared by every module. The CLI maps InputError and std::invalid_argument to exit
// code 2 (bad input) and everything else to exit code 1.

#include <stdexcept>
#include <string>

namespace refold {

/// Bad input from a user or a file: a missing or corrupt file, a wrong shape, NaN, a bad value.
/// The message names the file or field and what is wrong with it.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

/// A computation that cannot go on (for example a diverging simulation).
class ComputeError : public std::runtime_error {
 public:
  explicit ComputeError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace refold
