// PLY reader: ReadPly, then the grid-mesh and point-cloud checks the commands apply.
#include "core/ply.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = refold::fuzz::WriteScratch("in.ply", data, size);
  refold::fuzz::ExpectOnlyInputErrors([&] { refold::ReadGridMeshPly(path); });
  refold::fuzz::ExpectOnlyInputErrors([&] { refold::ReadPointCloudPly(path); });
  return 0;
}
