// NPY reader: ReadNpy and the voxel-grid reader on top of it.
#include "core/npy.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = refold::fuzz::WriteScratch("in.npy", data, size);
  refold::fuzz::ExpectOnlyInputErrors([&] { refold::ReadNpy(path); });
  refold::fuzz::ExpectOnlyInputErrors([&] { refold::ReadVoxelsNpy(path); });
  return 0;
}
