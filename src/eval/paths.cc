// Where the source tree is (compile-time), for the committed models/ that `refold demo` uses.
#include <string>

namespace refold::eval {

std::string DefaultModelsDir() { return std::string(REFOLD_SOURCE_ROOT) + "/models"; }

}  // namespace refold::eval
