#include "eval/estimation.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/stats.h"
#include "data/store.h"
#include "estimate/heading_sweep.h"
#include "estimate/train.h"
#include "nn/checkpoint.h"
#include "perception/image_io.h"
#include "perception/training_input.h"
#include "render/render.h"

namespace refold::eval {
namespace fs = std::filesystem;
using estimate::DatasetFrames;
using estimate::Estimate;
using estimate::Estimator;
using estimate::TruthFrame;

namespace {

// The occupied voxel centres of a grid (turned by `heading`), in the world frame.
Points VoxelCentresWorld(const VoxelGrid& g, const NormFrame& frame,
                         const perception::CanonicalHeading& heading = {}) {
  std::vector<Eigen::Vector3f> pts;
  for (int x = 0; x < kVoxels; ++x)
    for (int y = 0; y < kVoxels; ++y)
      for (int z = 0; z < kVoxels; ++z) {
        if (!g.at(x, y, z)) continue;
        const float zb = (z + 0.5f) / kVoxels;
        pts.emplace_back(-1.0f + (x + 0.5f) * 2.0f / kVoxels, -1.0f + (y + 0.5f) * 2.0f / kVoxels,
                         std::atanh(zb) / 3.0f);
      }
  Points p(static_cast<int>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) p.row(i) = pts[i].transpose();
  return frame.ToWorld(heading.Undo(p));
}

struct SetResult {
  std::vector<double> mu, refined, est_ms, ref_ms;
  std::vector<double> flat, mean_shape;  ///< the baselines' errors
};

// The training set's mean shape, normalized (each frame centred on its XY box, the dataset's
// own labeling), from `count` frames spread over the split.
Points MeanShape(const DatasetFrames& frames, long count) {
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(kVertices, 3);
  const long n = std::min(count, frames.size());
  for (long k = 0; k < n; ++k) {
    const Points m = frames.Get(k * frames.size() / n).mesh;
    sum += VtmFrame(m).ToNormalized(m).cast<double>();
  }
  return (sum / std::max<long>(n, 1)).cast<float>();
}

struct Example {
  Points truth, voxels, mu, refined;
  std::string label;
};

// One row of EstimationReport::frames_csv.
void AppendFrameRow(const DatasetFrames& frames, const TruthFrame& t,
                    const perception::TrainingInput& input, const std::string& set,
                    const std::string& split, double mu_err, double r_err, std::string* csv) {
  const auto header = frames.dataset().Header(t.sequence);
  int k = 0;
  while (k + 1 < static_cast<int>(header->spans.size()) && t.frame > header->spans[k][1]) ++k;
  const int holding = (t.grasped[0] >= 0) + (t.grasped[1] >= 0);
  char row[256];
  std::snprintf(row, sizeof row, "%s,%s,%d,%d,%d,%d,%d,%d,%d,%.6f,%.6f\n", set.c_str(),
                split.c_str(), t.sequence, t.frame, k, header->spans.empty() ? 0 : header->spans[k][0],
                header->spans.empty() ? 0 : header->spans[k][1], holding, input.visible_count,
                mu_err, r_err);
  *csv += row;
}

// Runs the tracker through the frames (in sequence order) and collects errors and times.
// The baselines: "the flat cloth" (the flat cloth centred on the input's frame) and "the mean
// shape" (`mean_shape`, normalized, in the input's frame); each scored like the net's mu.
// With `csv`, one row per frame is appended to it (EstimationReport::frames_csv), `set` and
// `split` naming where it came from.
void RunSet(Estimator& est, const DatasetFrames& frames, const std::string& name,
            const Points& mean_shape, SetResult* all, SetResult* first,
            std::vector<Example>* examples, int want_examples, const std::string& set,
            const std::string& split, std::string* csv) {
  const perception::TrainingInputOptions in = EvaluationInputOptions(est);
  Progress progress("eval estimation: " + name, frames.size(), "frames");
  int prev_seq = -1;
  const long n = frames.size();
  for (long i = 0; i < n; ++i) {
    TruthFrame t = frames.Get(i);
    if (t.sequence != prev_seq) est.Reset();
    prev_seq = t.sequence;
    const uint64_t seed = SplitMix64((static_cast<uint64_t>(t.sequence) << 32) ^ t.frame);
    perception::TrainingInput input =
        perception::SynthesizeTrainingInput(t.mesh, t.grippers, seed, in);
    if (input.voxels.Occupied() == 0) continue;
    // a net with hint inputs gets what the robot knows (where the cloth started, the held
    // vertices); the refinement gets no pins either way, as Table I's protocol
    const perception::VtmHints hints = input.Hints(t.grasped);
    Estimate e = est.FromVoxels(input.voxels, input.frame, {}, input.heading, &hints);
    const double mu_err = MinSymmetryVertexError(t.mesh, e.MuWorld());
    const double r_err = MinSymmetryVertexError(t.mesh, e.mesh);
    const double flat_err =
        MinSymmetryVertexError(t.mesh, input.frame.ToWorld(FlatCloth() * static_cast<float>(kNormScale)));
    const double mean_err = MinSymmetryVertexError(t.mesh, input.frame.ToWorld(mean_shape));
    if (csv) AppendFrameRow(frames, t, input, set, split, mu_err, r_err, csv);
    for (SetResult* s : {all, t.first_step ? first : nullptr}) {
      if (!s) continue;
      s->mu.push_back(mu_err);
      s->flat.push_back(flat_err);
      s->mean_shape.push_back(mean_err);
      s->refined.push_back(r_err);
      s->est_ms.push_back(e.estimation_ms);
      s->ref_ms.push_back(e.refinement_ms);
    }
    if (examples && want_examples > 0 && static_cast<int>(examples->size()) < want_examples &&
        i == (2 * static_cast<long>(examples->size()) + 1) * n / (2 * want_examples)) {
      examples->push_back({t.mesh, VoxelCentresWorld(input.voxels, input.frame, input.heading), e.MuWorld(),
                           e.mesh,
                           "sequence " + std::to_string(t.sequence) + ", frame " +
                               std::to_string(t.frame)});
    }
    if (i % 20 == 0 || i + 1 == n) progress.Update(i + 1, i + 1);
  }
  progress.Finish();
}

std::string Cell(const Summary& s, int digits = 4) {
  if (s.n == 0) return "n/a";
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.*f(%.*f)/%.*f", digits, s.mean, digits, s.std, digits, s.median);
  return buf;
}

}  // namespace

void EstimationEvalOptions::Validate() const {
  if (every < 1) throw InputError("--every must be >= 1");
  if (sequences < 1) throw InputError("--sequences must be >= 1");
  if (examples < 0) throw InputError("--examples must be >= 0");
  estimator.tracker.Validate();
}

namespace {

using SetResults = std::map<std::string, SetResult>;  // "<set>.<split>"

// Table I's and the baselines' summaries, Table II's times, the frame counts.
void AddTables(const SetResults& r, const std::vector<std::string>& sets, nlohmann::json* j) {
  for (const std::string& set : sets) {
    for (const std::string split : {"test", "train"}) {
      auto it = r.find(set + "." + split);
      if (it == r.end()) continue;
      (*j)["table1"][set]["mu"][split] = ToJson(Summarize(it->second.mu));
      (*j)["table1"][set]["refined"][split] = ToJson(Summarize(it->second.refined));
      (*j)["table1"][set]["flat_cloth"][split] = ToJson(Summarize(it->second.flat));
      (*j)["table1"][set]["mean_shape"][split] = ToJson(Summarize(it->second.mean_shape));
    }
  }
  for (const std::string set : {"main", "first_step"}) {
    const SetResult& s = r.at(set + ".test");
    (*j)["table2"][set]["estimation_ms"] = ToJson(Summarize(s.est_ms));
    (*j)["table2"][set]["refinement_ms"] = ToJson(Summarize(s.ref_ms));
  }
  (*j)["frames"] = {{"test", r.at("main.test").mu.size()}, {"train", r.at("main.train").mu.size()},
                    {"first_step_test", r.at("first_step.test").mu.size()}};
}

// The seam sweep of the flat cloth and of a fold (HeadingSweep): into the JSON, and its
// Markdown rows.
std::string AddSeamSweep(Estimator& est, const Points& folded, nlohmann::json* j) {
  std::string md;
  for (const auto& [label, shape] : {std::pair<std::string, Points>{"flat", FlatCloth()},
                                     std::pair<std::string, Points>{"folded", folded}}) {
    auto sweep = HeadingSweep(est, shape, 5);
    nlohmann::json rows = nlohmann::json::array();
    md += "| " + label + " |";
    for (const auto& p : sweep) {
      rows.push_back({{"turn_deg", p.turn_deg}, {"mu_error", p.mu_error},
                      {"mu_radius", p.mu_radius}, {"truth_radius", p.truth_radius}});
      char cell[32];
      std::snprintf(cell, sizeof cell, " %.3f |", p.mu_error);
      md += cell;
    }
    char worst[32];
    std::snprintf(worst, sizeof worst, " %.2f |\n", WorstOverMedian(sweep));
    md += worst;
    (*j)["heading_sweep"][label] = {{"turns", rows}, {"worst_over_median", WorstOverMedian(sweep)}};
  }
  return md;
}

// Fig. 6: per example, the truth, the voxel input, mu and the refined mesh.
cv::Mat Figure6(const std::vector<Example>& examples) {
  std::vector<cv::Mat> rows;
  for (const Example& ex : examples) {
    render::RenderOptions ro;
    ro.panel_size = 200;
    ro.fixed_centre = true;
    ro.centre = ex.truth.leftCols<2>().colwise().mean().cast<double>().transpose();
    rows.push_back(render::Caption(
        render::Tile({render::Caption(render::RenderMeshPanels(ex.truth, ro), "ground truth"),
                      render::Caption(render::RenderPointPanels(ex.voxels, ro), "voxel input"),
                      render::Caption(render::RenderMeshPanels(ex.mu, ro), "estimate (mu)"),
                      render::Caption(render::RenderMeshPanels(ex.refined, ro), "refined")}),
        ex.label));
  }
  return render::Tile(rows, true);
}

// The report in the paper's layout.
std::string Markdown(const EstimationEvalOptions& o, const SetResults& r,
                     const std::vector<std::string>& sets, const std::string& sweep_md) {
  auto find = [&](const std::string& key, auto field) {
    auto it = r.find(key);
    return it == r.end() ? Summary{} : Summarize(it->second.*field);
  };
  std::string md = "# Mesh estimation (paper Tables I and II)\n\nModel `" + o.model +
                   "`, dataset `" + o.dataset + "`, " + std::to_string(o.sequences) +
                   " sequences per split, every " + std::to_string(o.every) +
                   (o.every == 1 ? "st" : "th") + " frame (" +
                   std::to_string(r.at("main.test").mu.size()) + " test / " +
                   std::to_string(r.at("main.train").mu.size()) + " train frames).\n\n";
  md += "## Table I: mesh estimation accuracy\n\nError unit: length of the side of the cloth "
        "(min over the 8 labelings). mu: mu-component of the net's estimate. R: refined.\n\n";
  md += "| Set | Type | Test mean (st.dev.) / median | Train mean (st.dev.) / median |\n|---|---|---|---|\n";
  auto row = [&](const std::string& set, const std::string& label) {
    md += "| " + label + " | mu | " + Cell(find(set + ".test", &SetResult::mu)) + " | " +
          Cell(find(set + ".train", &SetResult::mu)) + " |\n";
    md += "|  | R | " + Cell(find(set + ".test", &SetResult::refined)) + " | " +
          Cell(find(set + ".train", &SetResult::refined)) + " |\n";
  };
  row("main", "Main set");
  row("first_step", "First step");
  for (const auto& s : sets)
    if (s != "main" && s != "first_step") row(s, s);
  md += "\nBaselines (no net): *flat* answers the flat cloth centred on the input, *mean* the "
        "training set's mean shape (2000 frames); a net that does not beat them by far has "
        "not learned.\n\n| Set | Baseline | Test mean (st.dev.) / median | Train mean "
        "(st.dev.) / median |\n|---|---|---|---|\n";
  for (const auto& set : sets) {
    if (r.find(set + ".test") == r.end()) continue;
    md += "| " + set + " | flat | " + Cell(find(set + ".test", &SetResult::flat)) + " | " +
          Cell(find(set + ".train", &SetResult::flat)) + " |\n";
    md += "| " + set + " | mean | " + Cell(find(set + ".test", &SetResult::mean_shape)) + " | " +
          Cell(find(set + ".train", &SetResult::mean_shape)) + " |\n";
  }
  md += "\n## Seam sweep\n\nThe shape turned about its centroid by 0, 5, ..., 85 degrees, each "
        "estimated on its own (mu, cloth lengths); last column: the worst turn over the "
        "median (a net without a labeling seam stays under 2).\n\n| shape |";
  for (int deg = 0; deg < 90; deg += 5) md += " " + std::to_string(deg) + "° |";
  md += " worst / median |\n|---|";
  for (int deg = 0; deg <= 90; deg += 5) md += "---|";
  md += "\n" + sweep_md;
  md += "\n## Table II: estimation and refinement time\n\nmean (st.dev.) / median, ms, this "
        "machine, batch 1, one thread. Estimation = voxels to mu, sigma (VtM forward); "
        "refinement = alignment + sign descent.\n\n| Time cost | Main set | First step |\n|---|---|---|\n";
  md += "| Estimation | " + Cell(find("main.test", &SetResult::est_ms), 2) + " | " +
        Cell(find("first_step.test", &SetResult::est_ms), 2) + " |\n";
  md += "| Refinement | " + Cell(find("main.test", &SetResult::ref_ms), 2) + " | " +
        Cell(find("first_step.test", &SetResult::ref_ms), 2) + " |\n";
  return md;
}

}  // namespace

EstimationReport RunEstimationEval(const EstimationEvalOptions& o) {
  o.Validate();
  const Stopwatch t0;
  Estimator est = Estimator::Load(o.model, o.estimator);
  auto ds = std::make_shared<const data::Dataset>(o.dataset);
  SetResults r;
  std::vector<Example> examples;
  EstimationReport report;
  std::string* csv = o.per_frame ? &report.frames_csv : nullptr;
  if (csv) {
    *csv = "set,split,sequence,frame,manipulation,manipulation_first,manipulation_last,holding,"
           "visible_vertices,mu_error,refined_error\n";
  }
  const Points mean_shape = MeanShape(DatasetFrames(ds, "train"), 2000);
  Points folded_example;  // the end of the first test sequence's first manipulation
  for (const std::string split : {"test", "train"}) {
    DatasetFrames frames(ds, split, false, o.every, o.sequences);
    if (frames.size() == 0) throw InputError(o.dataset + ": the " + split + " split has no frames");
    RunSet(est, frames, split, mean_shape, &r["main." + split], &r["first_step." + split],
           split == "test" ? &examples : nullptr, o.examples, "main", split, csv);
    if (split == "test") {
      DatasetFrames first(ds, "test", true, 1, 1);
      folded_example = first.Get(first.size() - 1).mesh;
    }
  }
  std::vector<std::string> sets = {"main", "first_step", "tshirt", "sweater", "swimsuit"};
  for (const std::string& dir : o.materials) {
    auto m = std::make_shared<const data::Dataset>(dir);
    std::string name = m->meta().value("material", fs::path(dir).filename().string());
    DatasetFrames frames(m, "test", false, o.every, o.sequences);
    if (frames.size() == 0) throw InputError(dir + ": the test split has no frames");
    RunSet(est, frames, name, mean_shape, &r[name + ".test"], nullptr, nullptr, 0, name, "test",
           csv);
    if (std::find(sets.begin(), sets.end(), name) == sets.end()) sets.push_back(name);
  }
  nlohmann::json& j = report.json;
  j["model"] = o.model;
  j["dataset"] = o.dataset;
  j["every"] = o.every;
  j["sequences_per_split"] = o.sequences;
  j["model_info"] = nn::ReadModelInfo(o.model, "vtm").config;
  j["units"] = {{"error", "cloth side lengths (min over the 8 labelings)"}, {"time", "ms"}};
  AddTables(r, sets, &j);
  const std::string sweep_md = AddSeamSweep(est, folded_example, &j);
  if (!examples.empty()) report.figure = Figure6(examples);
  j["wall_s"] = t0.Seconds();
  report.markdown = Markdown(o, r, sets, sweep_md);
  return report;
}

void WriteEstimationReport(EstimationReport* report, const std::string& prefix) {
  EnsureParentDirectory(prefix);
  if (!report->figure.empty()) {
    const std::string fig = prefix + "-fig6.png";
    render::WritePng(fig, report->figure);
    report->json["figure"] = fig;
    report->markdown += "\n## Fig. 6 style examples\n\n![examples](" +
                        fs::path(fig).filename().string() + ")\n";
  }
  if (!report->frames_csv.empty()) AtomicWriteString(prefix + "-frames.csv", report->frames_csv);
  AtomicWriteString(prefix + ".json", report->json.dump(2) + "\n");
  AtomicWriteString(prefix + ".md", report->markdown);
}

}  // namespace refold::eval
