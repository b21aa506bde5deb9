// Motions JSON, as `refold predict` and `refold correct` read it.
#include "fuzz/fuzz_input.h"
#include "predict/motions_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = refold::fuzz::WriteScratch("motions.json", data, size);
  refold::fuzz::ExpectOnlyInputErrors([&] { refold::predict::ReadMotionsJson(path); });
  return 0;
}
