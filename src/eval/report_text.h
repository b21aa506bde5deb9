#pragma once
// Numbers as the experiments' reports write them.

#include <iomanip>
#include <sstream>
#include <string>

namespace refold::eval {

/// x with `digits` decimals ("0.0298").
inline std::string Fixed(double x, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << x;
  return s.str();
}

/// x as a person writes it ("4", "0.5").
inline std::string Plain(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

}  // namespace refold::eval
