// An HDF5 file as a dataset part or a `refold sim` frames.h5: the part's attributes, the
// sequence ids, and every sequence with its positions, spans and meta.
#include "data/sequence_io.h"
#include <cmath>

#include "core/grid.h"
#include "core/sequence.h"
#include "data/h5.h"
#include "data/store.h"
#include "fuzz/fuzz_input.h"

namespace {

// With REFOLD_FUZZ_WRITE_SEEDS=DIR the harness writes its seeds there and exits: files of the
// project's own writer, small enough to fuzz (a 2-frame sequence file and an empty one).
void WriteSeeds(const std::string& dir) {
  using namespace refold;
  Sequence s;
  const Points flat = FlatCloth();
  for (int f = 0; f < 2; ++f) {
    for (int v = 0; v < kVertices; ++v) {
      for (int k = 0; k < 3; ++k) s.positions.push_back(flat(v, k) + 0.001f * f * (k == 2));
    }
    s.grasped.insert(s.grasped.end(), {static_cast<int16_t>(f ? -1 : 0), -1});
    s.hands.insert(s.hands.end(), 6, 0.0f);
    s.motions.insert(s.motions.end(), 6, 0.0f);
    s.table.insert(s.table.end(), 2, 0.0f);
  }
  s.manipulations.push_back({-1, -1, NAN, NAN, 0.3f, 0});
  s.spans.push_back({0, 1});
  data::WriteSequenceFile(dir + "/two_frames.h5", s, {{"material", "default"}});
  data::WriteSequenceFile(dir + "/empty.h5", Sequence{}, {});
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("REFOLD_FUZZ_WRITE_SEEDS")) {
    WriteSeeds(dir);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace refold;
  const std::string path = fuzz::WriteScratch("part.h5", data, size);
  fuzz::ExpectOnlyInputErrors([&] { data::ReadPartInfo(path); });
  fuzz::ExpectOnlyInputErrors([&] { data::ReadSequenceFile(path); });
  fuzz::ExpectOnlyInputErrors([&] {
    h5::Handle f = h5::OpenFile(path);
    for (int id : data::SequenceIds(f.id(), path)) {
      fuzz::ExpectOnlyInputErrors([&] { data::ReadSequence(f.id(), id, path); });
      fuzz::ExpectOnlyInputErrors([&] { data::ReadSpans(f.id(), id, path); });
      fuzz::ExpectOnlyInputErrors([&] { data::ReadSequenceMeta(f.id(), id, path); });
    }
  });
  return 0;
}
