#include "data/store.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"
#include "data/h5.h"
#include "data/sequence_io.h"

namespace refold::data {
namespace fs = std::filesystem;

std::string PartPath(const std::string& dir, int part) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "part-%05d.h5", part);
  return (fs::path(dir) / buf).string();
}

int PartCount(int sequences, int per_part) {
  return per_part > 0 ? (sequences + per_part - 1) / per_part : 0;
}

nlohmann::json MakeSplits(int n, bool test_only) {
  std::vector<int> train, val, test;
  if (test_only) {
    for (int i = 0; i < n; ++i) test.push_back(i);
  } else {
    if (n < 3) {
      throw InputError("a dataset needs at least 3 sequences (one each for train, val and test); "
                       "got " + std::to_string(n));
    }
    int held = std::max(1, static_cast<int>(std::lround(n * 100.0 / 3691.0)));
    int n_train = n - 2 * held;
    for (int i = 0; i < n; ++i) (i < n_train ? train : i < n_train + held ? val : test).push_back(i);
  }
  return {{"train", train}, {"val", val}, {"test", test}};
}

void DatasetStats::Add(const DatasetStats& o) {
  sequences += o.sequences;
  frames += o.frames;
  manipulations += o.manipulations;
  single_handed += o.single_handed;
  dual_handed += o.dual_handed;
  motion_frames += o.motion_frames;
  for (const auto& [k, v] : o.redraws) redraws[k] += v;
}

nlohmann::json DatasetStats::ToJson() const {
  nlohmann::json r = nlohmann::json::object();
  for (const auto& [k, v] : redraws) r[k] = v;
  return {{"sequences", sequences},
          {"frames", frames},
          {"manipulations", manipulations},
          {"single_handed", single_handed},
          {"dual_handed", dual_handed},
          {"motion_frames", motion_frames},
          {"mean_motion_frames",
           manipulations ? static_cast<double>(motion_frames) / manipulations : 0.0},
          {"redraws", r}};
}

DatasetStats DatasetStats::FromJson(const nlohmann::json& j) {
  DatasetStats s;
  s.sequences = j.value("sequences", 0L);
  s.frames = j.value("frames", 0L);
  s.manipulations = j.value("manipulations", 0L);
  s.single_handed = j.value("single_handed", 0L);
  s.dual_handed = j.value("dual_handed", 0L);
  s.motion_frames = j.value("motion_frames", 0L);
  if (j.contains("redraws")) {
    for (const auto& [k, v] : j["redraws"].items()) s.redraws[k] = v.get<long>();
  }
  return s;
}

std::vector<std::string> ConfigKeys() {
  return {"format",   "format_version", "grid",     "cloth_side",         "frame_time",
          "material", "friction",       "seed",     "sequences",          "sequences_per_part",
          "generator", "project_version", "splits"};
}

std::string ConfigDifference(const nlohmann::json& a, const nlohmann::json& b) {
  for (const std::string& k : ConfigKeys()) {
    bool ha = a.contains(k), hb = b.contains(k);
    if (ha != hb || (ha && a[k] != b[k])) return k;
  }
  return "";
}

nlohmann::json ReadMeta(const std::string& dir) {
  std::string path = (fs::path(dir) / "meta.json").string();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir + ": not a dataset directory (missing)");
  if (!fs::exists(path, ec)) throw InputError(dir + ": not a dataset directory (no meta.json)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileBytes(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || j.value("format", "") != "refold-dataset") {
    throw InputError(path + ": not a refold dataset (format != refold-dataset)");
  }
  if (j.value("format_version", -1) != kDatasetFormatVersion) {
    throw InputError(path + ": format_version " + j.value("format_version", nlohmann::json()).dump() +
                     " is not supported (expected " + std::to_string(kDatasetFormatVersion) + ")");
  }
  for (const char* k : {"sequences", "sequences_per_part", "splits"}) {
    if (!j.contains(k)) throw InputError(path + ": missing key " + k);
  }
  return j;
}

// ---------------------------------------------------------------------------------------------

PartWriter::PartWriter(const std::string& dir, int part, int first_sequence, int count,
                       const nlohmann::json& config)
    : path_(PartPath(dir, part)),
      tmp_(TempPathFor(path_)),
      part_(part),
      first_(first_sequence),
      count_(count),
      config_(config) {
  file_ = std::make_unique<h5::Handle>(h5::CreateFile(tmp_));
}

PartWriter::~PartWriter() {
  if (!finished_) {
    file_.reset();
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void PartWriter::Add(const Sequence& seq, const nlohmann::json& seq_meta,
                     const DatasetStats& stats) {
  if (added_ >= count_) throw std::logic_error("PartWriter: too many sequences");
  WriteSequence(file_->id(), first_ + added_, seq, seq_meta);
  stats_.Add(stats);
  ++added_;
}

void PartWriter::Finish() {
  if (added_ != count_) throw std::logic_error("PartWriter: part is not whole");
  hid_t f = file_->id();
  h5::WriteStringAttr(f, "format", "refold-dataset-part");
  h5::WriteIntAttr(f, "format_version", kDatasetFormatVersion);
  h5::WriteIntAttr(f, "part", part_);
  h5::WriteIntAttr(f, "first_sequence", first_);
  h5::WriteIntAttr(f, "sequences", count_);
  h5::WriteStringAttr(f, "config", config_.dump());
  h5::WriteStringAttr(f, "stats", stats_.ToJson().dump());
  if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0) throw InputError("cannot write " + path_);
  file_->CloseOrThrow(path_);
  file_.reset();
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) throw InputError("cannot rename " + tmp_ + " to " + path_ + ": " + ec.message());
  finished_ = true;
}

nlohmann::json ReadPartInfo(const std::string& path) {
  h5::Handle f = h5::OpenFile(path);
  if (!h5::HasAttr(f.id(), "format") ||
      h5::ReadStringAttr(f.id(), "format", path) != "refold-dataset-part") {
    throw InputError(path + ": not a refold dataset part");
  }
  nlohmann::json j;
  j["format_version"] = h5::ReadIntAttr(f.id(), "format_version", path);
  j["part"] = h5::ReadIntAttr(f.id(), "part", path);
  j["first_sequence"] = h5::ReadIntAttr(f.id(), "first_sequence", path);
  j["sequences"] = h5::ReadIntAttr(f.id(), "sequences", path);
  try {
    j["config"] = nlohmann::json::parse(h5::ReadStringAttr(f.id(), "config", path));
    j["stats"] = nlohmann::json::parse(h5::ReadStringAttr(f.id(), "stats", path));
  } catch (const nlohmann::json::exception&) {
    throw InputError(path + ": corrupt config or stats attribute");
  }
  return j;
}

// ---------------------------------------------------------------------------------------------

Dataset::Dataset(const std::string& dir, int max_open_parts, int max_headers)
    : dir_(dir), max_open_(std::max(1, max_open_parts)), max_headers_(std::max(1, max_headers)) {
  meta_ = ReadMeta(dir);
  sequences_ = meta_["sequences"].get<int>();
  per_part_ = meta_["sequences_per_part"].get<int>();
  if (sequences_ < 0 || per_part_ < 1) throw InputError(dir + "/meta.json: bad sequence counts");
}

Dataset::~Dataset() = default;

std::vector<int> Dataset::Split(const std::string& name) const {
  if (name == "all") {
    std::vector<int> ids(static_cast<size_t>(sequences_));
    for (int i = 0; i < sequences_; ++i) ids[static_cast<size_t>(i)] = i;
    return ids;
  }
  if (name != "train" && name != "val" && name != "test") {
    throw InputError("unknown split '" + name + "' (train, val, test or all)");
  }
  if (!meta_["splits"].contains(name)) return {};
  return meta_["splits"][name].get<std::vector<int>>();
}

void Dataset::CheckId(int seq) const {
  if (seq < 0 || seq >= sequences_) {
    throw InputError(dir_ + ": no sequence " + std::to_string(seq) + " (the dataset has " +
                     std::to_string(sequences_) + ")");
  }
}

std::shared_ptr<h5::Handle> Dataset::OpenPart(int part) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = open_.begin(); it != open_.end(); ++it) {
    if (it->first == part) {
      open_.splice(open_.begin(), open_, it);
      return it->second;
    }
  }
  std::string path = PartPath(dir_, part);
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw InputError(path + ": missing part (dataset incomplete? resume the generation or merge "
                            "the missing shard)");
  }
  auto h = std::make_shared<h5::Handle>(h5::OpenFile(path));
  open_.emplace_front(part, h);
  while (static_cast<int>(open_.size()) > max_open_) open_.pop_back();
  return h;
}

std::shared_ptr<const Sequence> Dataset::Header(int seq) const {
  CheckId(seq);
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = headers_.find(seq);
    if (it != headers_.end()) return it->second;
  }
  auto part = OpenPart(PartOf(seq));
  auto h = std::make_shared<const Sequence>(
      refold::data::ReadSequence(part->id(), seq, PartPath(dir_, PartOf(seq)), false));
  std::lock_guard<std::mutex> lock(mu_);
  if (headers_.emplace(seq, h).second) {
    header_order_.push_back(seq);
    while (static_cast<int>(header_order_.size()) > max_headers_) {
      headers_.erase(header_order_.front());
      header_order_.pop_front();
    }
  }
  return h;
}

std::vector<std::array<int32_t, 2>> Dataset::Spans(int seq) const {
  CheckId(seq);
  auto part = OpenPart(PartOf(seq));
  return refold::data::ReadSpans(part->id(), seq, PartPath(dir_, PartOf(seq)));
}

void Dataset::ReadPositions(int seq, int first, int count, float* out) const {
  CheckId(seq);
  auto part = OpenPart(PartOf(seq));
  refold::data::ReadPositions(part->id(), seq, first, count, out, PartPath(dir_, PartOf(seq)));
}

Points Dataset::Frame(int seq, int frame) const {
  Points p(kVertices, 3);
  ReadPositions(seq, frame, 1, p.data());
  return p;
}

Sequence Dataset::ReadSequence(int seq) const {
  CheckId(seq);
  auto part = OpenPart(PartOf(seq));
  return refold::data::ReadSequence(part->id(), seq, PartPath(dir_, PartOf(seq)), true);
}

nlohmann::json Dataset::SequenceMeta(int seq) const {
  CheckId(seq);
  auto part = OpenPart(PartOf(seq));
  return ReadSequenceMeta(part->id(), seq, PartPath(dir_, PartOf(seq)));
}

}  // namespace refold::data
