#include "eval/prediction.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/normalize.h"
#include "nn/threading.h"
#include "perception/image_io.h"
#include "predict/evaluate.h"
#include "predict/examples.h"
#include "predict/predictor.h"
#include "render/render.h"

namespace refold::eval {
namespace fs = std::filesystem;
namespace {

Points ToMeters(const torch::Tensor& normalized) {
  return predict::TensorToPoints(normalized) / static_cast<float>(kNormScale);
}

}  // namespace

void PredictionEvalOptions::Validate() const {
  if (train_examples < 0) throw InputError("--train-examples must be >= 0");
  if (max_test < 0) throw InputError("--max-test must be >= 0");
  if (!std::isfinite(angle_deg)) throw InputError("--angle must be finite");
}

namespace {

// Table III's rows at 50, 100 and 200 frames: the net's test and train errors, the baselines,
// the time, beside the paper's numbers.
void AddHorizons(const predict::Predictor& predictor,
                 const std::vector<predict::ManipulationExample>& test,
                 const std::vector<predict::ManipulationExample>& train, uint64_t seed,
                 nlohmann::json* json, std::string* markdown) {
  nlohmann::json& j = *json;
  std::string& md = *markdown;
  const double paper[3][3] = {{0.030, 0.029, 6.4}, {0.039, 0.034, 10.8}, {0.059, 0.058, 17.9}};
  int row = 0;
  for (int h : {50, 100, 200}) {
    auto te = predict::EvaluateHorizon(predictor, test, h, seed);
    auto tr = train.empty() ? predict::HorizonStats{}
                            : predict::EvaluateHorizon(predictor, train, h, seed + 1);
    auto key = std::to_string(h);
    j["table3"][key] = {{"test", te.mean},          {"train", tr.mean},
                        {"time_ms", te.time_ms},     {"test_sd", te.stddev},
                        {"test_median", te.median},  {"train_sd", tr.stddev},
                        {"time_median_ms", te.time_median_ms},
                        {"test_nothing_moves", te.still_mean},
                        {"test_kinematic", te.kinematic_mean},
                        {"paper", {{"test", paper[row][0]}, {"train", paper[row][1]},
                                   {"time_ms", paper[row][2]}}}};
    char line[256];
    std::snprintf(line, sizeof line,
                  "| %d | %.4f (%.4f) / %.4f | %.4f | %.4f | %.4f | %.1f ms | %.3f / %.3f / "
                  "%.1f ms |\n",
                  h, te.mean, te.stddev, te.median, te.still_mean, te.kinematic_mean, tr.mean,
                  te.time_ms,
                  paper[row][0], paper[row][1], paper[row][2]);
    md += line;
    ++row;
  }
}

// Rotation equivariance (learned from the augmentation, or exact with the canonical heading).
void AddRotationCheck(const predict::Predictor& predictor,
                      const std::vector<predict::ManipulationExample>& test, double angle_deg,
                      uint64_t seed, nlohmann::json* json, std::string* markdown) {
  double rad = angle_deg * M_PI / 180.0;
  auto plain = predict::EvaluateHorizon(predictor, test, 100, seed);
  auto turned = predict::EvaluateHorizon(predictor, test, 100, seed, rad);
  (*json)["rotation"] = {{"horizon", 100}, {"angle_deg", angle_deg},
                   {"unrotated", plain.mean}, {"rotated", turned.mean}};
  char rl[256];
  std::snprintf(rl, sizeof rl,
                "\nRotation check (horizon 100, inputs turned %.0f deg about z, prediction "
                "turned back): error %.4f rotated vs %.4f unrotated.\n",
                angle_deg, turned.mean, plain.mean);
  *markdown += rl;
}

// A picture along one manipulation: truth (top) against the prediction from frame 0 (bottom).
void AddAlong(const predict::Predictor& predictor, const predict::ManipulationExample& ex,
              PredictionReport* report) {
  nlohmann::json& j = report->json;
  torch::Tensor pred;
  auto along = predict::ErrorAlong(predictor, ex, &pred);
  std::vector<cv::Mat> top, bottom;
  const int64_t n = ex.steps();
  for (int k = 0; k <= 4; ++k) {
    int64_t f = n * k / 4;  // frame index 0..n
    render::RenderOptions ro;
    ro.fixed_centre = true;
    ro.panel_size = 200;
    ro.extent = 0.45;
    ro.title = "true, frame " + std::to_string(f);
    top.push_back(render::RenderMeshPanels(ToMeters(ex.positions[f]), ro));
    ro.title = f == 0 ? "input" : "predicted, err " + std::to_string(along[f - 1]).substr(0, 6);
    bottom.push_back(
        render::RenderMeshPanels(f == 0 ? ToMeters(ex.positions[0]) : ToMeters(pred[f - 1]), ro));
  }
  report->picture = render::Tile({render::Tile(top), render::Tile(bottom)}, true);
  j["along"] = {{"sequence", ex.sequence}, {"manipulation", ex.manipulation},
                {"frames", n}, {"error_per_frame", along}};
  report->along_caption =
      "Top: true shapes along test sequence " + std::to_string(ex.sequence) +
      " manipulation " + std::to_string(ex.manipulation) +
      "; bottom: predicted from frame 0 with the true motions. Error at the last frame " +
      std::to_string(along.back()) + ".\n";
}

}  // namespace

PredictionReport RunPredictionEval(const PredictionEvalOptions& o) {
  o.Validate();
  nn::ApplyThreadingPolicy();
  predict::ReuseFreedMemory();
  auto predictor = predict::Predictor::Load(o.model);
  auto test = predict::LoadExamples(o.dataset, "test", 0);
  if (o.max_test > 0 && static_cast<int>(test.size()) > o.max_test) test.resize(o.max_test);
  // 300 training manipulations: whole sequences until enough
  int seqs = std::max(1, (o.train_examples + 2) / 3);
  auto train = predict::LoadExamples(o.dataset, "train", seqs);
  if (static_cast<int>(train.size()) > o.train_examples) train.resize(o.train_examples);
  if (test.empty()) throw InputError(o.dataset + ": the test split is empty");
  PredictionReport report;
  nlohmann::json& j = report.json;
  j["model"] = o.model;
  j["dataset"] = o.dataset;
  j["dataset_id"] = predict::DatasetId(o.dataset);
  j["model_dataset_id"] = predictor.info().dataset_id;
  j["preset"] = predictor.config().preset;
  j["test_examples"] = test.size();
  j["train_examples"] = train.size();
  j["unit"] = "cloth side length (mean vertex distance at frame i + horizon)";
  std::string& md = report.markdown;
  md = "# Table III: prediction accuracy and time cost\n\nModel `" + o.model +
                   "` (preset " + predictor.config().preset + "), dataset `" + o.dataset +
                   "` (" + std::to_string(test.size()) + " test, " +
                   std::to_string(train.size()) +
                   " train manipulations). Error unit: side of the cloth; time: one "
                   "batch-1 prediction of the final shape on this CPU (1 thread).\n\n"
                   "\"Nothing moves\" is the error of taking the start shape s_i as the "
                   "prediction of s_{i+n} on the same test starts: a net that does not beat it "
                   "has not learned what the hands do. \"Kinematic\" moves each held vertex "
                   "with its hand (the summed motions) and leaves every other vertex where it "
                   "was.\n\n"
                   "| n_frames | test error (sd) / median | nothing moves (test) | kinematic "
                   "(test) | train error | time | paper test / train / time |\n"
                   "|---|---|---|---|---|---|---|\n";
  AddHorizons(predictor, test, train, o.seed, &j, &md);
  AddRotationCheck(predictor, test, o.angle_deg, o.seed, &j, &md);
  AddAlong(predictor, test.front(), &report);
  return report;
}

void WritePredictionReport(PredictionReport* report, const std::string& stem) {
  EnsureParentDirectory(stem);
  const std::string png = stem + "_along.png";
  render::WritePng(png, report->picture);
  report->json["along"]["picture"] = png;
  report->markdown += "\n![predicted vs true](" + fs::path(png).filename().string() + ")\n\n" +
                      report->along_caption;
  AtomicWriteString(stem + ".json", report->json.dump(2) + "\n");
  AtomicWriteString(stem + ".md", report->markdown);
}

}  // namespace refold::eval
