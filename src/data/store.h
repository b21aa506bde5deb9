#pragma once
// The on-disk dataset (docs/data-format.md): a directory with meta.json and part-NNNNN.h5 files.
// Part p holds sequences [p * P, min((p + 1) * P, N)) (P = sequences_per_part, N = sequences)
// under /sequences/<id>/ in the layout of data/sequence_io.h, plus root attributes naming the
// part and its statistics. Parts are written under a temporary name and renamed when whole, so
// a part file that exists is complete.

#include <hdf5.h>

#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace refold::h5 {
class Handle;
}

namespace refold::data {

/// Version of the directory layout ("format_version" of meta.json and of every part).
constexpr int kDatasetFormatVersion = 1;

/// "DIR/part-00003.h5".
std::string PartPath(const std::string& dir, int part);

/// Number of parts of a dataset of `sequences` sequences, `per_part` per part.
int PartCount(int sequences, int per_part);

/// Paper-proportioned splits of ids 0..n-1: val and test get round(n * 100 / 3691) sequences
/// each, at least 1 (3491/100/100 for 3691), train the rest, in id order (train first, then val,
/// then test). Throws InputError when n < 3. With `test_only` every id is in test.
nlohmann::json MakeSplits(int sequences, bool test_only = false);

/// Per-part (and whole-dataset) statistics, kept as the part's "stats" attribute.
struct DatasetStats {
  long sequences = 0, frames = 0, manipulations = 0, single_handed = 0, dual_handed = 0;
  long motion_frames = 0;                 ///< sum over manipulations
  std::map<std::string, long> redraws;    ///< reason -> count
  void Add(const DatasetStats& o);
  nlohmann::json ToJson() const;
  static DatasetStats FromJson(const nlohmann::json& j);
};

/// Keys of meta.json that define a dataset's configuration: two runs (or shards) whose values
/// agree produce parts that belong together.
std::vector<std::string> ConfigKeys();

/// Names the first configuration key whose value differs ("" when none).
std::string ConfigDifference(const nlohmann::json& a, const nlohmann::json& b);

/// Reads DIR/meta.json; throws InputError naming the file when missing or not valid JSON, or of
/// another format version.
nlohmann::json ReadMeta(const std::string& dir);

/// Writes one part atomically: root attributes format = "refold-dataset-part", format_version,
/// part, first_sequence, sequences, config (JSON of the config keys), stats.
/// `sequences[i]` is sequence first + i, `seq_meta[i]` its "meta" attribute.
class PartWriter {
 public:
  PartWriter(const std::string& dir, int part, int first_sequence, int count,
             const nlohmann::json& config);
  ~PartWriter();  ///< removes the temporary file unless Finish() ran
  /// Appends the next sequence (ids in order).
  void Add(const Sequence& seq, const nlohmann::json& seq_meta, const DatasetStats& stats);
  /// Closes and renames into place.
  void Finish();

 private:
  std::string path_, tmp_;
  int part_, first_, count_, added_ = 0;
  nlohmann::json config_;
  DatasetStats stats_;
  std::unique_ptr<h5::Handle> file_;
  bool finished_ = false;
};

/// Reads a part's root attributes {part, first_sequence, sequences, config, stats}; throws
/// InputError naming the file when it is not a readable part.
nlohmann::json ReadPartInfo(const std::string& path);

/// Read access to a dataset directory. Opens parts lazily (at most `max_open_parts` at a time)
/// and reads single frames or frame windows without loading whole sequences; per-sequence
/// headers (everything but positions, ~60 bytes a frame) are cached, at most `max_headers`.
/// Thread-safe.
class Dataset {
 public:
  explicit Dataset(const std::string& dir, int max_open_parts = 8, int max_headers = 512);
  ~Dataset();

  const std::string& dir() const { return dir_; }
  const nlohmann::json& meta() const { return meta_; }
  int sequences() const { return sequences_; }
  int sequences_per_part() const { return per_part_; }
  int parts() const { return PartCount(sequences_, per_part_); }
  int PartOf(int seq) const { return seq / per_part_; }
  /// Ids of split "train", "val", "test" (or "all"); throws InputError for another name.
  std::vector<int> Split(const std::string& name) const;

  /// Everything but positions of sequence `seq` (positions left empty). Cached.
  std::shared_ptr<const Sequence> Header(int seq) const;
  /// Spans of sequence `seq` only (not cached; cheap).
  std::vector<std::array<int32_t, 2>> Spans(int seq) const;
  /// Positions of frames [first, first + count) of `seq` into out (count * 1024 * 3 floats).
  void ReadPositions(int seq, int first, int count, float* out) const;
  /// One frame's positions as a 1024 x 3 mesh.
  Points Frame(int seq, int frame) const;
  /// The whole sequence (for inspection; training reads windows).
  Sequence ReadSequence(int seq) const;
  /// The "meta" attribute of sequence `seq` (redraw counts, motion frames).
  nlohmann::json SequenceMeta(int seq) const;

 private:
  std::shared_ptr<h5::Handle> OpenPart(int part) const;
  void CheckId(int seq) const;

  std::string dir_;
  nlohmann::json meta_;
  int sequences_ = 0, per_part_ = 1;
  int max_open_, max_headers_;
  mutable std::mutex mu_;
  mutable std::list<std::pair<int, std::shared_ptr<h5::Handle>>> open_;  // LRU, front = newest
  mutable std::map<int, std::shared_ptr<const Sequence>> headers_;
  mutable std::list<int> header_order_;
};

}  // namespace refold::data
