// `refold predict`, `refold eval prediction`, `refold bench predict`: the shape-transition
// predictor's single prediction, Table III evaluation and speed (docs/predictor.md).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/grid.h"
#include "core/normalize.h"
#include "core/ply.h"
#include "nn/threading.h"
#include "predict/bench.h"
#include "predict/evaluate.h"
#include "predict/examples.h"
#include "predict/motions_json.h"
#include "predict/predictor.h"
#include "render/render.h"

namespace refold::cli {
namespace {
namespace fs = std::filesystem;

void AddPredict(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "predict", "Predict the cloth shape at the end of a manipulation's motions");
  struct Args {
    std::string mesh, grasp, motions, model, out;
    bool all_frames = false;
    int settle = 0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--mesh", a->mesh, "start mesh (PLY, 32x32 grid, world frame, meters)")
      ->required();
  cmd->add_option("--grasp", a->grasp,
                  "\"U1 V1 U2 V2\": geodesic grasp points of hand 0 and hand 1 (nan nan: none)")
      ->required();
  cmd->add_option("--motions", a->motions,
                  "JSON per-frame hand motions, meters (e.g. `refold manip --json` output)")
      ->required();
  cmd->add_option("--model", a->model, "predictor model folder")->required();
  cmd->add_option("--out", a->out, "output directory")->required();
  cmd->add_flag("--all-frames", a->all_frames, "also write every predicted frame");
  cmd->add_option("--settle", a->settle, "zero-motion frames appended after the motions");
  cmd->callback([a] {
    nn::ApplyThreadingPolicy();
    const std::array<int, 2> grasped = ParseGrasp(a->grasp, "--grasp");
    if (a->settle < 0) throw InputError("--settle must be >= 0");
    Points mesh = ReadGridMeshPly(a->mesh);
    auto motions = predict::ReadMotionsJson(a->motions).motions;
    auto predictor = predict::Predictor::Load(a->model);
    EnsureDirectory(a->out);
    auto t0 = std::chrono::steady_clock::now();
    auto frames = predictor.PredictWorld(mesh, grasped, motions, a->settle, a->all_frames);
    double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const Points& final_mesh = frames.back();
    WriteGridMeshPly((fs::path(a->out) / "final.ply").string(), final_mesh);
    if (a->all_frames) {
      for (size_t f = 0; f < frames.size(); ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%04zu.ply", f + 1);
        WriteGridMeshPly((fs::path(a->out) / name).string(), frames[f]);
      }
    }
    RenderOptions ro;
    for (int h = 0; h < 2; ++h) {
      if (grasped[h] >= 0) ro.markers.push_back(mesh.row(grasped[h]).cast<double>().transpose());
    }
    ro.title = "start";
    cv::Mat start = RenderMeshPanels(mesh, ro);
    ro.markers.clear();
    ro.title = "predicted, frame " + std::to_string(frames.size());
    cv::Mat end = RenderMeshPanels(final_mesh, ro);
    WritePng((fs::path(a->out) / "final.png").string(), Tile({start, end}, true));
    std::printf("predicted %zu frames in %.1f ms; wrote %s/final.ply, final.png%s\n",
                motions.size() + a->settle, ms, a->out.c_str(),
                a->all_frames ? " and frame_NNNN.ply" : "");
  });
}

Points ToMeters(const torch::Tensor& normalized) {
  auto t = normalized.to(torch::kFloat32).contiguous();
  Points p(kVertices, 3);
  std::memcpy(p.data(), t.data_ptr<float>(), sizeof(float) * kVertices * 3);
  return p / static_cast<float>(kNormScale);
}

void AddEvalPrediction(CLI::App& app) {
  CLI::App* ev = Group(app, "eval", "Reproduce an experiment of the paper");
  auto* cmd = ev->add_subcommand(
      "prediction", "Table III: prediction error at horizons 50/100/200 and time per prediction");
  struct Args {
    std::string model, dataset, out;
    int train_examples = 300, max_test = 0;
    uint64_t seed = 1;
    double angle_deg = 60;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--model", a->model, "predictor model folder")->required();
  cmd->add_option("--dataset", a->dataset, "dataset directory")->required();
  cmd->add_option("--out", a->out, "report path stem: writes OUT.md, OUT.json, OUT_along.png")
      ->required();
  cmd->add_option("--train-examples", a->train_examples,
                  "training manipulations evaluated (paper: 300)");
  cmd->add_option("--max-test", a->max_test, "cap on test manipulations (0: all)");
  cmd->add_option("--seed", a->seed, "seed of the start frames");
  cmd->add_option("--angle", a->angle_deg, "rotation (degrees about z) of the equivariance check");
  cmd->callback([a] {
    EnsureParentDirectory(a->out);
    nn::ApplyThreadingPolicy();
    auto predictor = predict::Predictor::Load(a->model);
    auto test = predict::LoadExamples(a->dataset, "test", 0);
    if (a->max_test > 0 && static_cast<int>(test.size()) > a->max_test) test.resize(a->max_test);
    // 300 training manipulations: whole sequences until enough
    int seqs = std::max(1, (a->train_examples + 2) / 3);
    auto train = predict::LoadExamples(a->dataset, "train", seqs);
    if (static_cast<int>(train.size()) > a->train_examples) train.resize(a->train_examples);
    if (test.empty()) throw InputError(a->dataset + ": the test split is empty");
    nlohmann::json j;
    j["model"] = a->model;
    j["dataset"] = a->dataset;
    j["dataset_id"] = predict::DatasetId(a->dataset);
    j["model_dataset_id"] = predictor.info().dataset_id;
    j["preset"] = predictor.config().preset;
    j["test_examples"] = test.size();
    j["train_examples"] = train.size();
    j["unit"] = "cloth side length (mean vertex distance at frame i + horizon)";
    const double paper[3][3] = {{0.030, 0.029, 6.4}, {0.039, 0.034, 10.8}, {0.059, 0.058, 17.9}};
    std::string md = "# Table III: prediction accuracy and time cost\n\nModel `" + a->model +
                     "` (preset " + predictor.config().preset + "), dataset `" + a->dataset +
                     "` (" + std::to_string(test.size()) + " test, " +
                     std::to_string(train.size()) +
                     " train manipulations). Error unit: side of the cloth; time: one "
                     "batch-1 prediction of the final shape on this CPU (1 thread).\n\n"
                     "\"Nothing moves\" is the error of taking the start shape s_i as the "
                     "prediction of s_{i+n} on the same test starts: a net that does not beat it "
                     "has not learned what the hands do.\n\n"
                     "| n_frames | test error (sd) / median | nothing moves (test) | train error | "
                     "time | paper test / train / time |\n|---|---|---|---|---|---|\n";
    int row = 0;
    for (int h : {50, 100, 200}) {
      auto te = predict::EvaluateHorizon(predictor, test, h, a->seed);
      auto tr = train.empty() ? predict::HorizonStats{}
                              : predict::EvaluateHorizon(predictor, train, h, a->seed + 1);
      auto key = std::to_string(h);
      j["table3"][key] = {{"test", te.mean},          {"train", tr.mean},
                          {"time_ms", te.time_ms},     {"test_sd", te.stddev},
                          {"test_median", te.median},  {"train_sd", tr.stddev},
                          {"time_median_ms", te.time_median_ms},
                          {"test_nothing_moves", te.still_mean},
                          {"paper", {{"test", paper[row][0]}, {"train", paper[row][1]},
                                     {"time_ms", paper[row][2]}}}};
      char line[256];
      std::snprintf(line, sizeof line,
                    "| %d | %.4f (%.4f) / %.4f | %.4f | %.4f | %.1f ms | %.3f / %.3f / %.1f ms |\n",
                    h, te.mean, te.stddev, te.median, te.still_mean, tr.mean, te.time_ms,
                    paper[row][0], paper[row][1], paper[row][2]);
      md += line;
      std::fputs(line, stdout);
      ++row;
    }
    // rotation equivariance (learned from the augmentation)
    double rad = a->angle_deg * M_PI / 180.0;
    auto plain = predict::EvaluateHorizon(predictor, test, 100, a->seed);
    auto turned = predict::EvaluateHorizon(predictor, test, 100, a->seed, rad);
    j["rotation"] = {{"horizon", 100}, {"angle_deg", a->angle_deg},
                     {"unrotated", plain.mean}, {"rotated", turned.mean}};
    char rl[256];
    std::snprintf(rl, sizeof rl,
                  "\nRotation check (horizon 100, inputs turned %.0f deg about z, prediction "
                  "turned back): error %.4f rotated vs %.4f unrotated.\n",
                  a->angle_deg, turned.mean, plain.mean);
    md += rl;
    // a picture along one manipulation: truth (top) vs prediction from frame 0 (bottom)
    const auto& ex = test.front();
    torch::Tensor pred;
    auto along = predict::ErrorAlong(predictor, ex, &pred);
    std::vector<cv::Mat> top, bottom;
    const int64_t n = ex.steps();
    for (int k = 0; k <= 4; ++k) {
      int64_t f = n * k / 4;  // frame index 0..n
      RenderOptions ro;
      ro.fixed_centre = true;
      ro.panel_size = 200;
      ro.extent = 0.45;
      ro.title = "true, frame " + std::to_string(f);
      top.push_back(RenderMeshPanels(ToMeters(ex.positions[f]), ro));
      ro.title = f == 0 ? "input" : "predicted, err " + std::to_string(along[f - 1]).substr(0, 6);
      bottom.push_back(RenderMeshPanels(f == 0 ? ToMeters(ex.positions[0]) : ToMeters(pred[f - 1]), ro));
    }
    std::string png = a->out + "_along.png";
    WritePng(png, Tile({Tile(top), Tile(bottom)}, true));
    j["along"] = {{"sequence", ex.sequence}, {"manipulation", ex.manipulation},
                  {"frames", n}, {"error_per_frame", along}, {"picture", png}};
    md += "\n![predicted vs true](" + fs::path(png).filename().string() +
          ")\n\nTop: true shapes along test sequence " + std::to_string(ex.sequence) +
          " manipulation " + std::to_string(ex.manipulation) +
          "; bottom: predicted from frame 0 with the true motions. Error at the last frame " +
          std::to_string(along.back()) + ".\n";
    WriteJsonFile(a->out + ".json", j);
    AtomicWriteString(a->out + ".md", md);
    std::printf("wrote %s.md, %s.json, %s\n", a->out.c_str(), a->out.c_str(), png.c_str());
  });
}

void AddBenchPredict(CLI::App& app) {
  CLI::App* bench = Group(app, "bench", "Measure speed on this machine");
  auto* cmd = bench->add_subcommand("predict", "Speed of the shape-transition predictor");
  auto json = std::make_shared<bool>(false);
  auto preset = std::make_shared<std::string>("both");
  auto reps = std::make_shared<int>(10);
  auto model = std::make_shared<std::string>();
  cmd->add_flag("--json", *json, "print JSON");
  cmd->add_option("--model", *model, "also time this (trained) model folder");
  cmd->add_option("--preset", *preset, "compact, paper or both")
      ->check(CLI::IsMember({"compact", "paper", "both"}));
  cmd->add_option("--reps", *reps, "timed repetitions per case")->check(CLI::PositiveNumber);
  cmd->callback([=] {
    auto plan = nn::ApplyThreadingPolicy();
    std::vector<predict::BenchResult> all;
    for (std::string p : {"compact", "paper"}) {
      if (*preset != "both" && *preset != p) continue;
      auto r = predict::BenchPredictor(predict::PredictorConfig::Preset(p), *reps);
      all.insert(all.end(), r.begin(), r.end());
    }
    if (!model->empty()) {
      predict::Predictor loaded = predict::Predictor::Load(*model);
      auto r = predict::BenchPredictor(loaded, "model:" + loaded.config().preset, *reps);
      all.insert(all.end(), r.begin(), r.end());
    }
    if (*json) {
      nlohmann::json j = {{"threads", plan.ToString()}, {"results", predict::ToJson(all)}};
      std::cout << j.dump(1) << "\n";
      return;
    }
    std::printf("# %s\n# preset   case           frames batch  median ms   min ms\n",
                plan.ToString().c_str());
    for (const auto& r : all) {
      std::printf("%-9s %-14s %6d %5d %10.2f %8.2f\n", r.preset.c_str(), r.name.c_str(),
                  r.frames, r.batch, r.median_ms, r.min_ms);
    }
  });
}

CommandRegistrar reg_predict(40, AddPredict);
CommandRegistrar reg_eval(70, AddEvalPrediction);
CommandRegistrar reg_bench(90, AddBenchPredict);

}  // namespace
}  // namespace refold::cli
