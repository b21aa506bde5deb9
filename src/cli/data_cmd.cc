// `refold generate` and `refold dataset info|show|check|merge`: the simulated dataset of
// random manipulation sequences (paper §VII-B; layout in docs/data-format.md).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>

#include <opencv2/core.hpp>

#include "cli/command.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/progress.h"
#include "data/check.h"
#include "data/generate.h"
#include "data/sequence_io.h"
#include "data/store.h"
#include "render/render.h"

namespace refold::cli {
namespace fs = std::filesystem;
namespace {

// "I/N" -> (I, N); InputError otherwise or when out of range.
std::pair<int, int> ParseShard(const std::string& text) {
  int i = -1, n = -1;
  char slash = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d %c %d %c", &i, &slash, &n, &extra) != 3 || slash != '/') {
    throw InputError("--shard '" + text + "': expected I/N (e.g. 0/4)");
  }
  if (n < 1 || i < 0 || i >= n) {
    throw InputError("--shard " + text + " is out of range (I/N needs 0 <= I < N)");
  }
  return {i, n};
}

long DirectoryBytes(const std::string& dir) {
  long bytes = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec)) bytes += static_cast<long>(e.file_size(ec));
  }
  return bytes;
}

// The sequences this run will write: those of the shard's parts not on disk yet.
long SequencesToWrite(const data::GenerateOptions& o, const std::string& out,
                      const data::GenerateControl& c) {
  long todo = 0;
  for (int p = c.shard_index; p < data::PartCount(o.sequences, o.sequences_per_part);
       p += c.shard_count) {
    if (!fs::exists(data::PartPath(out, p))) {
      todo += std::min(o.sequences, (p + 1) * o.sequences_per_part) - p * o.sequences_per_part;
    }
  }
  return todo;
}

// What the run wrote, how fast, and whether the dataset is complete.
void PrintGenerateSummary(const data::GenerateOptions& o, const std::string& out,
                          const data::GenerateSummary& s, int jobs) {
  nlohmann::json meta = data::ReadMeta(out);
  int parts = data::PartCount(o.sequences, o.sequences_per_part);
  int present = 0;
  for (int p = 0; p < parts; ++p) present += fs::exists(data::PartPath(out, p));
  std::printf("%s: wrote %d part(s) (%ld sequences, %ld frames) in %.1f s, skipped %d complete "
              "part(s)\n",
              out.c_str(), s.parts_written, s.sequences_written, s.frames_written, s.wall_s,
              s.parts_skipped);
  if (s.sequences_written > 0) {
    std::printf("  %.1f frames/s, %.2f s/sequence (wall, %d job(s)); %.2f s/sequence of "
                "simulation per thread\n",
                s.frames_written / s.wall_s, s.wall_s / s.sequences_written, jobs,
                s.sim_s / s.sequences_written);
  }
  if (s.complete) {
    const auto& st = meta["stats"];
    std::printf("  complete: %d sequences, %ld frames, mean %.1f motion frames per "
                "manipulation, redraws %s, %.1f MB\n",
                o.sequences, st["frames"].get<long>(), st["mean_motion_frames"].get<double>(),
                st["redraws"].dump().c_str(), DirectoryBytes(out) / 1e6);
  } else {
    std::printf("  incomplete: %d of %d parts present (run the other shards, then `refold "
                "dataset merge`, or resume)\n",
                present, parts);
  }
}

void AddGenerate(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "generate",
      "Simulate a dataset of random manipulation sequences into a directory of HDF5 parts.\n"
      "Resumes an interrupted run (same command), --shard I/N writes every N-th part.\n"
      "Table I material test sets (100 first-in-sequence manipulations each):\n"
      "  refold generate --material tshirt --manipulations-per-sequence 1 --test-only \\\n"
      "      --sequences 100 --seed 101 --out datasets/test-tshirt   (likewise sweater, swimsuit)");
  auto o = std::make_shared<data::GenerateOptions>();
  auto out = std::make_shared<std::string>();
  auto jobs = std::make_shared<int>(1);
  auto shard = std::make_shared<std::string>("0/1");
  cmd->add_option("--sequences", o->sequences, "number of sequences N (paper: 3691)")->required();
  cmd->add_option("--seed", o->seed, "seed; sequence k depends only on (seed, k)");
  cmd->add_option("--out", *out, "dataset directory (created; resumed if it holds this dataset)")
      ->required();
  cmd->add_option("--jobs", *jobs, "simulation threads (the output is the same for any value)");
  cmd->add_option("--material", o->material, "cloth material: default, tshirt, sweater, swimsuit");
  cmd->add_option("--friction", o->friction, "cloth-table friction (default: the material's)");
  cmd->add_option("--shard", *shard, "I/N: write only the parts p with p % N == I");
  cmd->add_option("--sequences-per-part", o->sequences_per_part, "sequences per part file");
  cmd->add_option("--manipulations-per-sequence", o->manipulations_per_sequence,
                  "manipulations per sequence (paper: 3; material test sets: 1)");
  cmd->add_flag("--test-only", o->test_only, "put every sequence in the test split");
  cmd->add_option("--speed", o->speed, "gripper speed along the longer arc, m/s");
  AddArcHeightOption(cmd, &o->arc_height);
  cmd->add_option("--max-strain", o->max_strain, "redraw manipulations straining more than this");
  cmd->add_option("--max-displacement", o->max_displacement, "longest displacement (normalized)");
  cmd->add_option("--min-displacement", o->min_displacement, "shortest displacement (normalized)");
  cmd->add_option("--substeps", o->sim.substeps, "simulator substeps per frame");
  auto bending = std::make_shared<BendingFlags>();
  AddBendingOptions(cmd, bending.get());
  cmd->callback([=] {
    bending->ApplyTo(&o->sim);
    data::GenerateControl c;
    c.jobs = *jobs;
    std::tie(c.shard_index, c.shard_count) = ParseShard(*shard);
    o->Validate();
    c.Validate();
    if (*jobs > 1) cv::setNumThreads(1);  // parallel over sequences, not inside OpenCV
    const long todo = SequencesToWrite(*o, *out, c);
    Progress progress("generate", todo, "sequences");
    Stopwatch start;
    auto frames_per_s = [start](long frames) {
      double s = start.Seconds();
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.1f frames/s", s > 0 ? frames / s : 0.0);
      return std::string(buf);
    };
    long frames_done = 0;
    c.progress = [&](long done, long, long frames) {
      frames_done = frames;
      progress.Update(done, -1, frames_per_s(frames));
    };
    data::GenerateSummary s = data::Generate(*o, *out, c);
    if (todo > 0) progress.Finish(frames_per_s(frames_done));
    PrintGenerateSummary(*o, *out, s, *jobs);
  });
}

nlohmann::json InfoJson(const std::string& dir) {
  nlohmann::json meta = data::ReadMeta(dir);
  int n = meta["sequences"].get<int>();
  int per = meta["sequences_per_part"].get<int>();
  data::DatasetStats total;
  int present = 0;
  for (int p = 0; p < data::PartCount(n, per); ++p) {
    if (!fs::exists(data::PartPath(dir, p))) continue;
    ++present;
    total.Add(data::DatasetStats::FromJson(data::ReadPartInfo(data::PartPath(dir, p))["stats"]));
  }
  nlohmann::json st = total.ToJson();
  nlohmann::json j;
  j["directory"] = dir;
  j["complete"] = meta.value("complete", false);
  j["parts"] = data::PartCount(n, per);
  j["parts_present"] = present;
  j["sequences"] = st["sequences"];
  j["frames"] = st["frames"];
  j["manipulations"] = st["manipulations"];
  j["single_handed"] = st["single_handed"];
  j["dual_handed"] = st["dual_handed"];
  j["mean_motion_frames"] = st["mean_motion_frames"];
  j["redraws"] = st["redraws"];
  j["splits"] = {{"train", meta["splits"]["train"].size()},
                 {"val", meta["splits"]["val"].size()},
                 {"test", meta["splits"]["test"].size()}};
  j["bytes"] = DirectoryBytes(dir);
  j["bytes_per_frame"] = st["frames"].get<long>() ? j["bytes"].get<double>() / st["frames"].get<long>() : 0.0;
  nlohmann::json m = meta;
  m.erase("splits");
  m.erase("stats");
  j["metadata"] = m;
  return j;
}

void AddInfo(CLI::App* group) {
  auto* cmd = group->add_subcommand("info", "Summarize a dataset directory");
  auto dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("DIR", *dir, "dataset directory")->required();
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    nlohmann::json j = InfoJson(*dir);
    if (*json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    const auto& m = j["metadata"];
    std::printf("%s: %s, %d of %d parts\n", dir->c_str(),
                j["complete"].get<bool>() ? "complete" : "INCOMPLETE",
                j["parts_present"].get<int>(), j["parts"].get<int>());
    std::printf("  sequences %ld, frames %ld, manipulations %ld (single-handed %ld, dual-handed "
                "%ld), mean motion frames %.1f\n",
                j["sequences"].get<long>(), j["frames"].get<long>(),
                j["manipulations"].get<long>(), j["single_handed"].get<long>(),
                j["dual_handed"].get<long>(), j["mean_motion_frames"].get<double>());
    std::printf("  redraws %s\n", j["redraws"].dump().c_str());
    std::printf("  splits train %zu / val %zu / test %zu\n", j["splits"]["train"].get<size_t>(),
                j["splits"]["val"].get<size_t>(), j["splits"]["test"].get<size_t>());
    std::printf("  %.1f MB on disk, %.0f bytes/frame\n", j["bytes"].get<double>() / 1e6,
                j["bytes_per_frame"].get<double>());
    std::printf("  material %s, friction %g, seed %s, cloth %g m, frame %g s, refold %s\n",
                m["material"].get<std::string>().c_str(), m["friction"].get<double>(),
                m["seed"].dump().c_str(), m["cloth_side"].get<double>(),
                m["frame_time"].get<double>(), m["project_version"].get<std::string>().c_str());
  });
}

void AddShow(CLI::App* group) {
  auto* cmd = group->add_subcommand("show", "Render one frame (top-down and lateral panels, PNG)");
  auto dir = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto seq = std::make_shared<int>(0);
  auto frame = std::make_shared<int>(0);
  cmd->add_option("DIR", *dir, "dataset directory")->required();
  cmd->add_option("--seq", *seq, "sequence id")->required();
  cmd->add_option("--frame", *frame, "frame within the sequence")->required();
  cmd->add_option("--out", *out, "PNG to write")->required();
  cmd->callback([=] {
    data::Dataset ds(*dir);
    auto h = ds.Header(*seq);
    if (*frame < 0 || *frame >= h->frames()) {
      throw InputError("--frame " + std::to_string(*frame) + ": sequence " + std::to_string(*seq) +
                       " has frames 0.." + std::to_string(h->frames() - 1));
    }
    Points mesh = ds.Frame(*seq, *frame);
    int k = 0;
    for (int i = 0; i < h->manipulation_count(); ++i) {
      if (h->spans[i][0] <= *frame) k = i;
    }
    render::RenderOptions o;
    const auto& m = h->manipulations[k];
    // mark the grasped vertices (or, once released, the manipulation's grasp points)
    for (int hand = 0; hand < 2; ++hand) {
      int v = h->grasped[2 * *frame + hand];
      if (v < 0) {
        double u = m[2 * hand], w = m[2 * hand + 1];
        if (std::isnan(u)) continue;
        v = NearestVertex(u, w);
      }
      o.markers.push_back(mesh.row(v).cast<double>());
    }
    char title[160];
    std::snprintf(title, sizeof title, "seq %d frame %d: manipulation %d (%s-handed, frames %d-%d)",
                  *seq, *frame, k, std::isnan(m[2]) ? "single" : "dual", h->spans[k][0],
                  h->spans[k][1]);
    o.title = title;
    render::WritePng(*out, render::RenderMeshPanels(mesh, o));
  });
}

void AddCheck(CLI::App* group) {
  auto* cmd = group->add_subcommand(
      "check", "Verify every part (shapes, finite values, spans, motions, splits); exit 2 on problems");
  auto dir = std::make_shared<std::string>();
  cmd->add_option("DIR", *dir, "dataset directory")->required();
  cmd->callback([=] {
    std::vector<std::string> problems = data::CheckDataset(*dir);
    for (const auto& p : problems) std::cout << p << "\n";
    if (!problems.empty()) {
      throw InputError(*dir + ": " + std::to_string(problems.size()) + " problem(s) found");
    }
    std::cout << *dir << ": ok\n";
  });
}

void AddMerge(CLI::App* group) {
  auto* cmd = group->add_subcommand(
      "merge", "Join shard directories into the dataset a single run would have made");
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  cmd->add_option("DIRS", *dirs, "shard directories")->required();
  cmd->add_option("--out", *out, "output directory")->required();
  cmd->callback([=] {
    data::MergeDatasets(*dirs, *out);
    std::printf("%s: merged %zu director%s, complete\n", out->c_str(), dirs->size(),
                dirs->size() == 1 ? "y" : "ies");
  });
}

void AddDataCommands(CLI::App& app) {
  AddGenerate(app);
  CLI::App* group = Group(app, "dataset", "Inspect, check and merge datasets");
  AddInfo(group);
  AddShow(group);
  AddCheck(group);
  AddMerge(group);
}

CommandRegistrar reg(30, AddDataCommands);

}  // namespace
}  // namespace refold::cli
