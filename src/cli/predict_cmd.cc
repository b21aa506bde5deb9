// `refold predict`, `refold eval prediction`, `refold bench predict`: the shape-transition
// predictor's single prediction, Table III evaluation and speed (docs/predictor.md).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/grid.h"
#include "core/normalize.h"
#include "core/ply.h"
#include "eval/prediction.h"
#include "nn/threading.h"
#include "predict/bench.h"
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
  cmd->add_option("--settle", a->settle,
                  "zero-motion frames appended after the motions, in [0, 1000]")
      ->check(CLI::Range(0, 1000));
  cmd->callback([a] {
    nn::ApplyThreadingPolicy();
    predict::ReuseFreedMemory();
    const std::array<int, 2> grasped = ParseGrasp(a->grasp, "--grasp");
    Points mesh = ReadGridMeshPly(a->mesh);
    auto motions = predict::ReadMotionsJson(a->motions).motions;
    auto predictor = predict::Predictor::Load(a->model);
    EnsureDirectory(a->out);
    Stopwatch t0;
    auto frames = predictor.PredictWorld(mesh, grasped, motions, a->settle, a->all_frames);
    double ms =
        t0.Milliseconds();
    const Points& final_mesh = frames.back();
    WriteGridMeshPly((fs::path(a->out) / "final.ply").string(), final_mesh);
    if (a->all_frames) {
      for (size_t f = 0; f < frames.size(); ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%04zu.ply", f + 1);
        WriteGridMeshPly((fs::path(a->out) / name).string(), frames[f]);
      }
    }
    render::RenderOptions ro;
    for (int h = 0; h < 2; ++h) {
      if (grasped[h] >= 0) ro.markers.push_back(mesh.row(grasped[h]).cast<double>().transpose());
    }
    ro.title = "start";
    cv::Mat start = render::RenderMeshPanels(mesh, ro);
    ro.markers.clear();
    ro.title = "predicted, frame " + std::to_string(frames.size());
    cv::Mat end = render::RenderMeshPanels(final_mesh, ro);
    render::WritePng((fs::path(a->out) / "final.png").string(), render::Tile({start, end}, true));
    std::printf("predicted %zu frames in %.1f ms; wrote %s/final.ply, final.png%s\n",
                motions.size() + a->settle, ms, a->out.c_str(),
                a->all_frames ? " and frame_NNNN.ply" : "");
  });
}

void AddEvalPrediction(CLI::App& app) {
  CLI::App* ev = Group(app, "eval", "Reproduce an experiment of the paper");
  auto* cmd = ev->add_subcommand(
      "prediction", "Table III: prediction error at horizons 50/100/200 and time per prediction");
  struct Args {
    eval::PredictionEvalOptions eval;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  eval::PredictionEvalOptions& e = a->eval;
  cmd->add_option("--model", e.model, "predictor model folder")->required();
  cmd->add_option("--dataset", e.dataset, "dataset directory")->required();
  cmd->add_option("--out", a->out, "report path stem: writes OUT.md, OUT.json, OUT_along.png")
      ->required();
  cmd->add_option("--train-examples", e.train_examples,
                  "training manipulations evaluated (paper: 300)");
  cmd->add_option("--max-test", e.max_test, "cap on test manipulations (0: all)");
  cmd->add_option("--seed", e.seed, "seed of the start frames");
  cmd->add_option("--angle", e.angle_deg, "rotation (degrees about z) of the equivariance check");
  cmd->callback([a] {
    EnsureParentDirectory(a->out);  // before the long work
    eval::PredictionReport report = eval::RunPredictionEval(a->eval);
    eval::WritePredictionReport(&report, a->out);
    std::fputs(report.markdown.c_str(), stdout);
    std::printf("wrote %s.md, %s.json, %s_along.png\n", a->out.c_str(), a->out.c_str(),
                a->out.c_str());
  });
}


// A training run's validation curve: (samples seen = step x batch, validation MSE) per epoch.
struct Curve {
  std::string label;
  std::vector<double> samples, val;
};

Curve ReadCurve(const std::string& dir) {
  Curve c;
  c.label = fs::path(dir).lexically_normal().filename().string();
  if (c.label.empty()) c.label = fs::path(dir).lexically_normal().parent_path().filename();
  std::ifstream in(fs::path(dir) / "train_log.csv");
  if (!in) throw InputError(dir + ": no train_log.csv");
  double batch = 16;
  std::ifstream mj(fs::path(dir) / "model.json");
  if (mj) {
    try {
      auto j = nlohmann::json::parse(mj);
      batch = j.at("training").value("batch", 16.0);
    } catch (const nlohmann::json::exception&) {
      throw InputError(dir + "/model.json: not JSON with a training section");
    }
  }
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) cols.push_back(f);
  }
  auto col = [&](const std::string& name) {
    for (size_t k = 0; k < cols.size(); ++k) {
      if (cols[k] == name) return static_cast<int>(k);
    }
    throw InputError(dir + "/train_log.csv: no column " + name);
  };
  const int step = col("step"), val = col("val_loss");
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) v.push_back(std::atof(f.c_str()));
    if (static_cast<int>(v.size()) <= std::max(step, val)) continue;
    if (v[step] > 0 && v[val] > 0) {
      c.samples.push_back(v[step] * batch);
      c.val.push_back(v[val]);
    }
  }
  if (c.samples.empty()) throw InputError(dir + "/train_log.csv: no epochs logged");
  return c;
}

// Log-log plot of the curves (OpenCV drawing; decade grid with 2 and 5 ticks).
cv::Mat PlotCurves(const std::vector<Curve>& curves, const std::string& title) {
  const int w = 900, h = 560, left = 90, right = 230, top = 50, bottom = 70;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double x0 = 1e300, x1 = 0, y0 = 1e300, y1 = 0;
  for (const auto& c : curves) {
    for (size_t k = 0; k < c.samples.size(); ++k) {
      x0 = std::min(x0, c.samples[k]);
      x1 = std::max(x1, c.samples[k]);
      y0 = std::min(y0, c.val[k]);
      y1 = std::max(y1, c.val[k]);
    }
  }
  double lx0 = std::floor(std::log10(x0)), lx1 = std::ceil(std::log10(x1));
  double ly0 = std::floor(std::log10(y0)), ly1 = std::ceil(std::log10(y1));
  if (lx1 <= lx0) lx1 = lx0 + 1;
  if (ly1 <= ly0) ly1 = ly0 + 1;
  auto px = [&](double x) {
    return left + static_cast<int>((std::log10(x) - lx0) / (lx1 - lx0) * (w - left - right));
  };
  auto py = [&](double y) {
    return h - bottom - static_cast<int>((std::log10(y) - ly0) / (ly1 - ly0) * (h - top - bottom));
  };
  const cv::Scalar grid(225, 225, 225), ink(0, 0, 0);
  auto label = [&](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return std::string(b);
  };
  for (double d = lx0; d <= lx1; ++d) {
    for (double m : {1.0, 2.0, 5.0}) {
      double x = m * std::pow(10.0, d);
      if (std::log10(x) > lx1 + 1e-9) break;
      cv::line(img, {px(x), top}, {px(x), h - bottom}, grid, 1);
      cv::putText(img, label(x), {px(x) - 18, h - bottom + 22}, cv::FONT_HERSHEY_SIMPLEX, 0.42,
                  ink, 1, cv::LINE_AA);
    }
  }
  for (double d = ly0; d <= ly1; ++d) {
    for (double m : {1.0, 2.0, 5.0}) {
      double y = m * std::pow(10.0, d);
      if (std::log10(y) > ly1 + 1e-9) break;
      cv::line(img, {left, py(y)}, {w - right, py(y)}, grid, 1);
      cv::putText(img, label(y), {8, py(y) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.42, ink, 1,
                  cv::LINE_AA);
    }
  }
  cv::rectangle(img, {left, top}, {w - right, h - bottom}, ink, 1);
  cv::putText(img, "training samples seen (windows = steps x batch)",
              {left + 80, h - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  cv::putText(img, "validation MSE (normalized units^2)", {8, top - 12},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, ink, 1, cv::LINE_AA);
  cv::putText(img, title, {left + 200, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, ink, 1, cv::LINE_AA);
  const cv::Scalar colours[] = {{200, 60, 20}, {20, 140, 20}, {20, 20, 200}, {150, 20, 150},
                                {20, 150, 170}, {100, 100, 100}};
  for (size_t c = 0; c < curves.size(); ++c) {
    const cv::Scalar col = colours[c % 6];
    std::vector<cv::Point> pts;
    for (size_t k = 0; k < curves[c].samples.size(); ++k) {
      pts.push_back({px(curves[c].samples[k]), py(curves[c].val[k])});
    }
    cv::polylines(img, pts, false, col, 2, cv::LINE_AA);
    for (const auto& p : pts) cv::circle(img, p, 3, col, -1, cv::LINE_AA);
    const int ly = top + 20 + 24 * static_cast<int>(c);
    cv::line(img, {w - right + 12, ly - 4}, {w - right + 36, ly - 4}, col, 2, cv::LINE_AA);
    cv::putText(img, curves[c].label, {w - right + 42, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink,
                1, cv::LINE_AA);
  }
  return img;
}

void AddPredictionCurve(CLI::App& app) {
  CLI::App* ev = Group(app, "eval", "Reproduce an experiment of the paper");
  auto* cmd = ev->add_subcommand(
      "prediction-curve",
      "Learning curves of predictor trainings: validation MSE against samples seen, log-log PNG");
  auto runs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto title = std::make_shared<std::string>("predictor: validation MSE vs samples seen");
  cmd->add_option("--run", *runs, "training folder (train_log.csv, model.json); repeatable")
      ->required();
  cmd->add_option("--out", *out, "PNG to write")->required();
  cmd->add_option("--title", *title, "title line");
  cmd->callback([=] {
    std::vector<Curve> curves;
    for (const auto& r : *runs) curves.push_back(ReadCurve(r));
    EnsureParentDirectory(*out);
    render::WritePng(*out, PlotCurves(curves, *title));
    std::printf("wrote %s (%zu curves)\n", out->c_str(), curves.size());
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
  cmd->add_option("--preset", *preset, "compact, paper, both (compact and paper), vertex or grid")
      ->check(CLI::IsMember({"compact", "paper", "both", "vertex", "grid"}));
  cmd->add_option("--reps", *reps, "timed repetitions per case")->check(CLI::PositiveNumber);
  cmd->callback([=] {
    auto plan = nn::ApplyThreadingPolicy();
    predict::ReuseFreedMemory();
    std::vector<predict::BenchResult> all;
    for (std::string p : {"compact", "paper", "vertex", "grid"}) {
      if (!(*preset == p || (*preset == "both" && (p == "compact" || p == "paper")))) continue;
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
CommandRegistrar reg_curve(71, AddPredictionCurve);

}  // namespace
}  // namespace refold::cli
