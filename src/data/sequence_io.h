#pragma once
// HDF5 storage of one Sequence (core/sequence.h) under /sequences/<NNNNNN>/ of a file, the
// layout shared by dataset parts and a single run's frames.h5 (docs/data-format.md):
//
//   positions     [F,32,32,3] f32  chunked one frame at a time, shuffle + deflate
//   grasped       [F,2]       i16  vertex held by hand 0 / hand 1, -1 if none
//   hands         [F,2,3]     f32  gripper positions, NaN when a hand holds nothing
//   motions       [F,2,3]     f32  motions[f] = hands[f+1] - hands[f], zero when settling
//   table         [F,2]       f32  table XY offset
//   manipulations [K,6]       f32  u1 v1 u2 v2 dx dy (NaN NaN: single-handed)
//   spans         [K,2]       i32  first and last frame of each manipulation, inclusive
//   attribute "meta": JSON text (per-sequence metadata, e.g. redraw counts)

#include <hdf5.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace refold::data {

/// Version of the per-sequence layout (the "format_version" attribute of every file).
constexpr int kSequenceFormatVersion = 1;

/// "sequences/000042": the group of sequence `id`.
std::string SequenceGroupName(int id);

/// Writes `seq` as sequence `id` into the open file (the group must not exist). `meta` goes into
/// the group's "meta" attribute. Throws InputError when the sequence is inconsistent
/// (array sizes that disagree with the frame count).
void WriteSequence(hid_t file, int id, const Sequence& seq, const nlohmann::json& meta = {},
                   int deflate = 4);

/// Reads sequence `id`. With `positions` false the positions array is left empty (everything
/// else is read: a few hundred bytes per frame). Throws InputError naming `what` (the file) and
/// the sequence on missing datasets or wrong shapes.
Sequence ReadSequence(hid_t file, int id, const std::string& what, bool positions = true);

/// Reads positions of frames [first, first + count) of sequence `id` into `out`
/// (count x 1024 x 3 floats) without reading the other frames.
void ReadPositions(hid_t file, int id, int first, int count, float* out, const std::string& what);

/// Only the spans [K][2] of sequence `id` (cheap: for indexing a split).
std::vector<std::array<int32_t, 2>> ReadSpans(hid_t file, int id, const std::string& what);

/// The "meta" attribute of sequence `id` (empty object when absent).
nlohmann::json ReadSequenceMeta(hid_t file, int id, const std::string& what);

/// The ids of the sequences in an open file, ascending.
std::vector<int> SequenceIds(hid_t file, const std::string& what);

/// Checks a sequence against the layout's rules: array sizes, finite positions, grasp indices,
/// NaN hands exactly where no vertex is held, motions[f] = hands[f+1] - hands[f] (to 1e-5 m),
/// zero motion in the release and settle frames, spans contiguous from frame 0 to the last frame
/// with at least `settle_frames` settle frames each. Returns the problems found (empty: valid),
/// each a short sentence.
std::vector<std::string> ValidateSequence(const Sequence& seq, int settle_frames = 40);

/// Writes a single run's frames (`refold sim`, `refold fold`): one sequence (id 0) in the same
/// layout, root attributes format = "refold-sequences", format_version, and "meta" = `attrs`.
/// Written under a temporary name and renamed; throws InputError when `path` is not writable.
void WriteSequenceFile(const std::string& path, const Sequence& seq,
                       const nlohmann::json& attrs = {});

/// Reads a file written by WriteSequenceFile (or the first sequence of a dataset part).
Sequence ReadSequenceFile(const std::string& path);

/// The root "meta" attribute of a file written by WriteSequenceFile (empty object if absent).
nlohmann::json ReadSequenceFileAttrs(const std::string& path);

}  // namespace refold::data
