#include "core/sequence.h"

#include <utility>

namespace refold {

void AppendSequence(Sequence&& run, Sequence* seq) {
  if (seq->frames() == 0) {
    *seq = std::move(run);
    return;
  }
  const int first = seq->frames() - 1;
  for (int k = 0; k < 2; ++k) seq->grasped[2 * first + k] = run.grasped[k];
  for (int k = 0; k < 6; ++k) {
    seq->hands[6 * first + k] = run.hands[k];
    seq->motions[6 * first + k] = run.motions[k];
  }
  auto append = [](auto& dst, const auto& src, size_t per_frame) {
    dst.insert(dst.end(), src.begin() + per_frame, src.end());
  };
  append(seq->positions, run.positions, 3 * kVertices);
  append(seq->grasped, run.grasped, 2);
  append(seq->hands, run.hands, 6);
  append(seq->motions, run.motions, 6);
  append(seq->table, run.table, 2);
  for (size_t k = 0; k < run.spans.size(); ++k) {
    seq->manipulations.push_back(run.manipulations[k]);
    seq->spans.push_back({run.spans[k][0] + first, run.spans[k][1] + first});
  }
}

}  // namespace refold
