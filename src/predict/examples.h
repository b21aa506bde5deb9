#pragma once
// Training and evaluation examples of the predictor: one manipulation each, in its own
// normalized frame (DESIGN.md: centred on the XY box of the cloth at the manipulation's first
// frame, scaled by kNormScale; motions only scaled). Adapter over the data module's store
// (data/store.h Dataset) and core's Sequence; plus synthetic examples for tests and smoke runs.

#include <torch/torch.h>

#include <string>
#include <vector>

#include "core/rng.h"
#include "core/sequence.h"

namespace refold::predict {

struct ManipulationExample {
  torch::Tensor positions;  ///< [n+1, 1024, 3] float32, normalized (frame 0 = the first frame)
  torch::Tensor motions;    ///< [n, 6] float32, normalized; motions[f] moves frame f to f + 1
  torch::Tensor grasped;    ///< [n+1, 2] int64, vertex held by hand 0 / hand 1 (-1: none)
  int sequence = -1;        ///< source sequence id (-1: synthetic)
  int manipulation = -1;    ///< index within the sequence
  int64_t frames() const { return positions.size(0); }   ///< n + 1
  int64_t steps() const { return motions.size(0); }      ///< n
};

/// Manipulation `k` of `seq` (frames spans[k][0]..spans[k][1]). Throws InputError when the
/// sequence is inconsistent (sizes, NaN positions).
ManipulationExample ExampleFromSequence(const Sequence& seq, int k, int sequence_id = -1);

/// Every manipulation of the sequences of `split` ("train", "val", "test", "all") of the dataset
/// in `dir`, at most `max_sequences` sequences (0: all). Progress on stderr when `progress`.
std::vector<ManipulationExample> LoadExamples(const std::string& dir, const std::string& split,
                                              int max_sequences = 0, bool progress = true);

/// The dataset's identity for model.json: "<dir basename>:<seed>:<sequences>".
std::string DatasetId(const std::string& dir);

/// Deterministic synthetic manipulations (a soft, learnable cloth-like motion: vertices follow
/// the grasped corner(s) with a weight falling off with geodesic distance, then settle), for
/// tests and smoke training. `frames` = n + 1 per example; the last `settle` motions are zero.
std::vector<ManipulationExample> SyntheticExamples(int count, int frames, int settle,
                                                   uint64_t seed);

/// A training batch (paper §V-C): per example a random start i in [0, n), input s_i with its
/// grasp flags and motions m_{i:n-1}, targets s_{i+1:n}; padded to the longest, with a mask.
struct Batch {
  torch::Tensor shape;    ///< [B, 1024, 5]
  torch::Tensor motions;  ///< [B, T, 6] (zero padded)
  torch::Tensor target;   ///< [B, T, 1024, 3] (zero padded)
  torch::Tensor mask;     ///< [B, T] 1 where a target frame exists
};

/// `max_frames` > 0 caps T (the window after i); `rotate` draws an angle about z per example and
/// turns meshes and motions together; `fixed_start` >= 0 uses start min(fixed_start, n-1) (val).
Batch MakeBatch(const std::vector<const ManipulationExample*>& examples, Rng* rng, bool rotate,
                int max_frames, int fixed_start = -1);

/// The same with each example's start frame given (`starts[k]` in [0, n_k)); draws only the
/// rotation angles from `rng`.
Batch MakeBatchAt(const std::vector<const ManipulationExample*>& examples,
                  const std::vector<int64_t>& starts, Rng* rng, bool rotate, int max_frames);

/// Turns [..., 3]-last tensors (positions or per-hand motion triples) about z by `angle`.
torch::Tensor RotateZ(const torch::Tensor& xyz, double angle);

/// The masked MSE of a prediction [B, T, 1024, 3] against a batch's target.
torch::Tensor MaskedMse(const torch::Tensor& prediction, const Batch& batch);

}  // namespace refold::predict
