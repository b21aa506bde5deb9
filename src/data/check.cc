#include "data/check.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "data/sequence_io.h"
#include "data/store.h"

namespace refold::data {
namespace fs = std::filesystem;

// A checklist in the order of the header's promise, each check a few lines that add to the
// same list of problems; its length is the list's.
std::vector<std::string> CheckDataset(const std::string& dir) {
  std::vector<std::string> problems;
  nlohmann::json meta = ReadMeta(dir);
  int n = meta["sequences"].get<int>();
  int per = meta["sequences_per_part"].get<int>();
  nlohmann::json config;
  for (const std::string& k : ConfigKeys()) {
    if (meta.contains(k)) config[k] = meta[k];
  }
  // splits: disjoint, in range, covering every id
  std::vector<int> seen(static_cast<size_t>(n), 0);
  for (const char* s : {"train", "val", "test"}) {
    if (!meta["splits"].contains(s)) {
      problems.push_back(std::string("splits: no ") + s + " split");
      continue;
    }
    for (const auto& v : meta["splits"][s]) {
      int id = v.get<int>();
      if (id < 0 || id >= n) {
        problems.push_back(std::string("splits: ") + s + " names sequence " + std::to_string(id) +
                           ", outside 0.." + std::to_string(n - 1));
      } else if (seen[static_cast<size_t>(id)]++) {
        problems.push_back("sequence " + std::to_string(id) + ": in more than one split");
      }
    }
  }
  for (int id = 0; id < n; ++id) {
    if (!seen[static_cast<size_t>(id)]) problems.push_back("sequence " + std::to_string(id) + ": in no split");
  }
  DatasetStats total;
  bool all = true;
  for (int p = 0; p < PartCount(n, per); ++p) {
    std::string path = PartPath(dir, p);
    int first = p * per, count = std::min(n, first + per) - first;
    if (!fs::exists(path)) {
      problems.push_back("part " + std::to_string(p) + " (sequences " + std::to_string(first) +
                         "-" + std::to_string(first + count - 1) + "): missing");
      all = false;
      continue;
    }
    nlohmann::json info;
    try {
      info = ReadPartInfo(path);
    } catch (const InputError& e) {
      problems.push_back("part " + std::to_string(p) + " (sequences " + std::to_string(first) +
                         "-" + std::to_string(first + count - 1) + "): " + e.what());
      all = false;
      continue;
    }
    if (info["part"] != p || info["first_sequence"] != first || info["sequences"] != count) {
      problems.push_back(path + ": holds part " + info["part"].dump() + " (sequences from " +
                         info["first_sequence"].dump() + "), expected part " + std::to_string(p));
    }
    if (!ConfigDifference(info["config"], config).empty()) {
      problems.push_back(path + ": configuration differs from meta.json (" +
                         ConfigDifference(info["config"], config) + ")");
    }
    total.Add(DatasetStats::FromJson(info["stats"]));
    Dataset ds(dir, 1, 1);
    DatasetStats part_stats;
    for (int id = first; id < first + count; ++id) {
      try {
        Sequence s = ds.ReadSequence(id);
        for (const auto& q : ValidateSequence(s)) {
          problems.push_back("sequence " + std::to_string(id) + ": " + q);
        }
        part_stats.frames += s.frames();
        part_stats.manipulations += s.manipulation_count();
        const nlohmann::json m = ds.SequenceMeta(id);
        if (!m.is_object()) {
          problems.push_back("sequence " + std::to_string(id) + ": meta is not a JSON object");
        }
      } catch (const std::exception& e) {
        problems.push_back("sequence " + std::to_string(id) + ": " + e.what());
      }
    }
    DatasetStats recorded = DatasetStats::FromJson(info["stats"]);
    if (recorded.frames != part_stats.frames || recorded.manipulations != part_stats.manipulations) {
      problems.push_back(path + ": stats attribute disagrees with the sequences it holds");
    }
  }
  // files that look like parts but are not the dataset's: a merge or a copy went wrong
  const int parts = PartCount(n, per);
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    int p = -1;
    char tail = 0;
    if (std::sscanf(name.c_str(), "part-%d.h%c", &p, &tail) == 2 &&
        (p < 0 || p >= parts || name != fs::path(PartPath(dir, p)).filename().string())) {
      problems.push_back(entry.path().string() + ": not a part of this dataset (it has " +
                         std::to_string(parts) + " parts, part-00000.h5 to " +
                         fs::path(PartPath(dir, parts - 1)).filename().string() + ")");
    }
  }
  if (all && meta.value("complete", false) && meta.contains("stats") &&
      meta["stats"] != total.ToJson()) {
    problems.push_back("meta.json: stats disagree with the parts' stats");
  }
  if (all && !meta.value("complete", false)) {
    problems.push_back("meta.json: every part is present but the dataset is not marked complete "
                       "(rerun the generate command to finalize it)");
  }
  return problems;
}

}  // namespace refold::data
