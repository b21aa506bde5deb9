// `refold estimate`, `refold train vtm`, `refold eval estimation`, `refold bench estimate`:
// shape estimation (paper §IV, §VII-D; docs/estimation.md).

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <numeric>

#include "cli/command.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/metrics.h"
#include "core/npy.h"
#include "core/output_set.h"
#include "core/ply.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/stats.h"
#include "data/store.h"
#include "estimate/estimator.h"
#include "estimate/heading_sweep.h"
#include "estimate/train.h"
#include "eval/estimation.h"
#include "nn/checkpoint.h"
#include "nn/threading.h"
#include "perception/camera.h"
#include "perception/image_io.h"
#include "perception/training_input.h"
#include "render/render.h"

namespace refold::cli {
namespace fs = std::filesystem;
using namespace refold::estimate;
namespace {

// ---------------------------------------------------------------- refold estimate

struct EstimateArgs {  // the command's flags
  std::string points, voxels, color, depth, camera, model, out, png, mu, sigma, centre;
  bool json = false, no_refine = false;
};

// The estimate from whichever input was given.
Estimate EstimateFromInput(const EstimateArgs& a, Estimator& est) {
  if (!a.points.empty()) {
    Points p = ReadPointCloudPly(a.points);
    if (p.rows() == 0) throw InputError(a.points + ": the point cloud is empty");
    return est.FromPoints(p);
  }
  if (!a.voxels.empty()) {
    if (est.model().config().canonical_heading)
      throw InputError(a.model + " reads voxel grids turned into its canonical heading: give "
                                  "--points or --color/--depth/--camera");
    VoxelGrid g = ReadVoxelsNpy(a.voxels);
    NormFrame f;
    if (!a.centre.empty()) {
      auto c = ParseNumbers(a.centre, 2, "--centre");
      f.centre = {c[0], c[1]};
    }
    return est.FromVoxels(g, f);
  }
  const perception::Camera cam = perception::ReadCameraJson(a.camera);
  return est.FromRgbd(perception::ReadColorPng(a.color), perception::ReadDepthPng(a.depth), cam);
}

// --out, and --mu, --sigma and --png when asked: all files or none.
void WriteEstimateOutputs(const EstimateArgs& a, const Estimate& e) {
  OutputSet out;
  WriteGridMeshPly(out.Stage(a.out), e.mesh);
  if (!a.mu.empty()) WriteGridMeshPly(out.Stage(a.mu), e.MuWorld());
  if (!a.sigma.empty()) {
    NpyArray arr;
    arr.dtype = "<f4";
    arr.shape = {static_cast<size_t>(kVertices), 3};
    Points s = e.SigmaWorld();
    arr.bytes.resize(kVertices * 3 * sizeof(float));
    std::memcpy(arr.bytes.data(), s.data(), arr.bytes.size());
    WriteNpy(out.Stage(a.sigma), arr);
  }
  if (!a.png.empty()) {
    render::RenderOptions ro;
    ro.title = "refined estimate";
    render::WritePng(out.Stage(a.png), render::RenderMeshPanels(e.mesh, ro));
  }
  out.Commit();
}

// --json: what the estimate took and how the refinement went.
nlohmann::json EstimateJson(const EstimateArgs& a, const Estimate& e) {
  return {{"out", a.out},
          {"input_points", e.input_points},
          {"dropped_points", e.dropped_points},
          {"occupied_voxels", e.occupied_voxels},
          {"estimation_ms", e.estimation_ms},
          {"refinement_ms", e.refinement_ms},
          {"refine",
           {{"iterations", e.track.refine.iterations},
            {"initial_loss", e.track.refine.initial_loss},
            {"final_loss", e.track.refine.final_loss},
            {"converged", e.track.refine.converged}}},
          {"frame_centre", {e.track.frame.centre.x(), e.track.frame.centre.y()}},
          {"sigma_mean_m2", e.SigmaWorld().mean()}};
}

void RunEstimate(const EstimateArgs& a) {
  const int inputs = !a.points.empty() + !a.voxels.empty() + !a.color.empty();
  if (inputs != 1) {
    throw InputError("give exactly one input: --points, --voxels or --color/--depth/--camera");
  }
  if (!a.color.empty() && (a.depth.empty() || a.camera.empty()))
    throw InputError("--color needs --depth and --camera");
  // the outputs are checked before the work: a bad path fails fast, and none is half-written
  for (const std::string* path : {&a.out, &a.mu, &a.sigma, &a.png}) {
    if (!path->empty()) OutputSet::CheckTarget(*path);
  }
  EstimatorOptions o;
  o.tracker.refine_enabled = !a.no_refine;
  Estimator est = Estimator::Load(a.model, o);
  const Estimate e = EstimateFromInput(a, est);
  WriteEstimateOutputs(a, e);
  if (a.json) std::cout << EstimateJson(a, e).dump(2) << "\n";
}

void AddEstimate(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "estimate",
      "Estimate the cloth mesh from a point cloud, a voxel grid or an RGBD frame (VtM net + "
      "refinement); writes the refined 32x32 mesh in the world frame");
  auto a = std::make_shared<EstimateArgs>();
  auto* g_points = cmd->add_option("--points", a->points, "point cloud PLY (world frame, meters)");
  auto* g_voxels = cmd->add_option("--voxels", a->voxels,
                                   "voxel grid NPY (uint8 [32][32][32], normalized VtM frame)");
  auto* g_color = cmd->add_option("--color", a->color, "registered colour PNG (8-bit, 3 channels)");
  cmd->add_option("--depth", a->depth, "depth PNG (16-bit, millimetres)");
  cmd->add_option("--camera", a->camera, "camera JSON (intrinsics + pose)");
  cmd->add_option("--centre", a->centre,
                  "with --voxels: world XY centre \"X Y\" (m) of the voxel frame (default 0 0)");
  cmd->add_option("--model", a->model, "VtM model folder (model.pt + model.json)")->required();
  cmd->add_option("--out", a->out, "refined mesh PLY to write (world frame, meters)")->required();
  cmd->add_option("--png", a->png, "also draw the mesh (top-down and lateral panels)");
  cmd->add_option("--mu", a->mu, "also write mu as a mesh PLY (world frame)");
  cmd->add_option("--sigma", a->sigma, "also write sigma (variances, m^2) as NPY float32 [1024][3]");
  cmd->add_flag("--json", a->json, "print a JSON summary on stdout");
  cmd->add_flag("--no-refine", a->no_refine, "write mu without refinement");
  g_points->excludes(g_voxels)->excludes(g_color);
  g_voxels->excludes(g_color);
  cmd->callback([a] { RunEstimate(*a); });
}

// ---------------------------------------------------------------- refold train vtm

struct TrainVtmArgs {  // the command's flags
  std::string preset = "conv", dataset, out, optimizer = "adam", schedule = "cosine";
  std::vector<int> hidden, conv_channels;
  bool resume = false, quiet = false, canonical = true, paper_recipe = false, hints = false;
  int max_sequences = -1;
  std::vector<std::string> extra_datasets;
  VtmTrainOptions o;
};

// An extra dataset's frames train beside --dataset's only when they are of the same cloth,
// made the same way (only the seed and the sequence count may differ).
void CheckExtraDataset(const data::Dataset& main, const data::Dataset& extra,
                       const std::string& name) {
  for (const char* key : {"format_version", "cloth_side", "frame_time", "grid", "material",
                          "friction", "generator"}) {
    if (main.meta().value(key, nlohmann::json()) != extra.meta().value(key, nlohmann::json())) {
      throw InputError("--extra-dataset " + name + ": its meta.json \"" + key +
                       "\" differs from --dataset's (an extra dataset must be made by the same "
                       "`refold generate` flags but --seed and --sequences)");
    }
  }
}

// The training options the flags ask for: --paper-recipe's defaults under the flags given.
void ResolveTrainVtmOptions(TrainVtmArgs& a, const CLI::App& cmd) {
  if (a.paper_recipe) {
    auto unset = [&cmd](const char* flag) { return cmd.count(flag) == 0; };
    if (unset("--optimizer")) a.optimizer = "signsgd";
    if (unset("--schedule")) a.schedule = "exponential";
    if (unset("--lr")) a.o.lr = 2e-4;
    if (unset("--lr-min")) a.o.lr_min = 1e-5;
    if (unset("--beta-nll")) a.o.beta_nll = 0;
    if (unset("--canonical-heading")) a.canonical = false;
    if (unset("--keep-footprint")) a.o.input.keep_footprint = false;
    if (unset("--epochs")) a.o.epochs = 30;
    if (unset("--warmup-steps")) a.o.warmup_steps = 0;
    if (unset("--preset")) a.preset = "compact";  // the paper's dense input layer
  }
  a.o.net = VtmConfig::FromPreset(a.preset);
  if (!a.hidden.empty()) {
    if (a.hidden.size() > 8) throw InputError("--hidden: at most 8 layers");
    a.o.net.hidden = a.hidden;
    a.o.net.preset = "custom";
  }
  if (!a.conv_channels.empty()) {
    if (a.o.net.encoder != "conv") throw InputError("--conv-channels needs --preset conv");
    if (a.conv_channels.size() > 5) throw InputError("--conv-channels: at most 5 convolutions");
    a.o.net.conv_channels = a.conv_channels;
    a.o.net.preset = "custom";
  }
  a.o.optimizer = a.optimizer == "adam" ? VtmOptimizer::kAdam : VtmOptimizer::kSignSgd;
  a.o.schedule = a.schedule == "cosine" ? LrSchedule::kCosine : LrSchedule::kExponential;
  a.o.net.canonical_heading = a.canonical;
  a.o.net.hint_inputs = a.hints;
  a.o.input.canonical_heading = a.canonical;
  a.o.progress = !a.quiet;
  a.o.Validate();
}

void RunTrainVtm(TrainVtmArgs& a, const CLI::App& cmd) {
  nn::ApplyThreadingPolicy();
  ResolveTrainVtmOptions(a, cmd);
  auto ds = std::make_shared<const data::Dataset>(a.dataset);
  DatasetFrames main_train(ds, "train", false, 1, a.max_sequences);
  DatasetFrames val(ds, "val");
  if (main_train.size() == 0) throw InputError(a.dataset + ": the train split has no frames");
  if (val.size() == 0) throw InputError(a.dataset + ": the val split has no frames");
  auto dataset_id = [](const data::Dataset& d, const std::string& dir) {
    return d.meta().value("dataset_id", fs::path(dir).filename().string());
  };
  std::string id = dataset_id(*ds, a.dataset);
  // every sequence of an extra dataset trains (its splits are not the main one's); validation
  // and the reports stay on --dataset's own splits
  std::vector<std::unique_ptr<DatasetFrames>> extras;
  std::vector<const FrameSet*> parts = {&main_train};
  for (const std::string& dir : a.extra_datasets) {
    auto extra = std::make_shared<const data::Dataset>(dir);
    CheckExtraDataset(*ds, *extra, dir);
    extras.push_back(std::make_unique<DatasetFrames>(extra, "all"));
    parts.push_back(extras.back().get());
    id += " + " + dataset_id(*extra, dir);
  }
  const JoinedFrames train(parts);
  if (!a.quiet) {
    std::cerr << "train vtm: " << train.size() << " train frames";
    if (!extras.empty()) std::cerr << " (" << main_train.size() << " of " << a.dataset << ")";
    std::cerr << ", " << val.size() << " val frames, preset " << a.preset << " ("
              << a.o.net.ParameterCount() << " parameters)\n";
  }
  VtmTrainSummary s = TrainVtm(train, val, a.out, a.o, a.resume, id);
  std::printf("trained %d epochs (%d this run, %.1f s each), best epoch %d: val loss %.2f, "
              "val mu error %.4f cloth lengths -> %s\n",
              s.epochs_done, s.epochs_this_run, s.seconds_per_epoch, s.best_epoch,
              s.best_val_loss, s.best_val_mu_error, a.out.c_str());
}

// The flags, one per statement: a list as long as the command's options.
void AddTrainVtm(CLI::App& app) {
  CLI::App* train = Group(app, "train", "Train a net");
  auto* cmd = train->add_subcommand("vtm", "Train the Voxel-to-Mesh net on a dataset "
                                           "(min-over-labelings NLL; docs/estimation.md)");
  auto a = std::make_shared<TrainVtmArgs>();
  // the defaults are the measured best recipe (docs/estimation.md, "Training")
  a->o.epochs = 40;
  a->o.lr = 1e-3;
  a->o.lr_min = 1e-5;
  a->o.warmup_steps = 200;
  a->o.beta_nll = 0.5;
  a->o.input.keep_footprint = true;
  cmd->add_option("--hidden", a->hidden,
                  "hidden widths instead of the preset's, comma-separated, the first the input "
                  "layer's (each in [1, 8192]; the preset then names the recipe only)")
      ->delimiter(',')
      ->check(CLI::Range(1, 8192));
  cmd->add_option("--preset", a->preset,
                  "net: conv (compact's layers behind a convolutional input encoder; our "
                  "addition), compact (the paper's dense input layer, <= 40 MB), paper (4 x "
                  "4096), tiny (tests)")
      ->check(CLI::IsMember({"compact", "conv", "paper", "tiny"}))
      ->capture_default_str();
  cmd->add_option("--conv-channels", a->conv_channels,
                  "with --preset conv: output channels of each stride-2 convolution, "
                  "comma-separated (at most 5, each in [1, 4096])")
      ->delimiter(',')
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--dataset", a->dataset, "dataset directory (meta.json + part-*.h5)")->required();
  cmd->add_option("--out", a->out, "model folder (model.pt, model.json, log.csv, checkpoint/)")
      ->required();
  cmd->add_option("--epochs", a->o.epochs, "epochs (a resumed run continues up to this many)")
      ->capture_default_str();
  cmd->add_flag("--resume", a->resume, "continue from OUT/checkpoint");
  cmd->add_option("--stop-after", a->o.stop_after_epochs,
                  "epochs this run trains before it stops (0: all; --resume continues)")
      ->capture_default_str();
  cmd->add_option("--samples-per-epoch", a->o.samples_per_epoch, "random train frames per epoch")
      ->capture_default_str();
  cmd->add_option("--val-samples", a->o.val_samples, "fixed validation frames")->capture_default_str();
  cmd->add_option("--batch", a->o.batch_size, "samples per step")->capture_default_str();
  cmd->add_option("--optimizer", a->optimizer, "adam or signsgd (the paper's)")
      ->check(CLI::IsMember({"adam", "signsgd"}))->capture_default_str();
  cmd->add_option("--lr", a->o.lr, "peak learning rate (Adam) / step (SignSGD)")->capture_default_str();
  cmd->add_option("--schedule", a->schedule,
                  "cosine (warm-up, then cosine to --lr-min at the last step) or exponential "
                  "(lr * lr-decay^epoch, floored at --lr-min)")
      ->check(CLI::IsMember({"cosine", "exponential"}))->capture_default_str();
  cmd->add_option("--lr-min", a->o.lr_min, "final (cosine) / floor (exponential) learning rate")
      ->capture_default_str();
  cmd->add_option("--lr-decay", a->o.lr_decay, "per-epoch factor (exponential)")->capture_default_str();
  cmd->add_option("--warmup-steps", a->o.warmup_steps, "steps of linear warm-up (cosine)")
      ->capture_default_str();
  cmd->add_option("--beta-nll", a->o.beta_nll, "beta of the beta-NLL, in [0, 1] (0: the paper's NLL)")
      ->capture_default_str();
  cmd->add_option("--canonical-heading", a->canonical,
                  "voxelize in the cloud's canonical heading (true/false)")->capture_default_str();
  cmd->add_flag("--hint-inputs", a->hints,
                "the net also takes what the robot knows beside the cloud: where the cloth "
                "started and which vertex each hand holds, where (our addition; "
                "docs/estimation.md)");
  cmd->add_option("--hint-lr-scale", a->o.hint_lr_scale,
                  "with --hint-inputs and Adam: the hint weight's learning rate as a multiple of "
                  "--lr, in (0, 1e4]")->capture_default_str();
  cmd->add_option("--heading-jitter-deg", a->o.input.heading_jitter_deg,
                  "augmentation: turn the canonical input by U(-j, j) degrees")->capture_default_str();
  cmd->add_option("--keep-footprint", a->o.input.keep_footprint,
                  "augmentation: tilt about the cloud's centroid and keep points under the table "
                  "(true/false)")->capture_default_str();
  cmd->add_flag("--paper-recipe", a->paper_recipe,
                "the paper's recipe: SignSGD, lr 2e-4 x 0.9^epoch (floor 1e-5), plain NLL, no "
                "canonical heading, tilt about the origin, 30 epochs, the compact preset (the "
                "paper's dense input layer); options given beside it win");
  cmd->add_option("--workers", a->o.workers, "input-synthesis threads beside training (0: none)")
      ->capture_default_str();
  cmd->add_option("--seed", a->o.seed, "seed of frame draws, inputs and init")->capture_default_str();
  cmd->add_option("--init", a->o.init_from,
                  "start from this model folder's weights (same net; fine-tuning with a fresh "
                  "optimizer and schedule)");
  cmd->add_option("--max-sequences", a->max_sequences, "use only the first N train sequences");
  cmd->add_option("--extra-dataset", a->extra_datasets,
                  "more training data: every sequence of this dataset (made by the same "
                  "`refold generate` flags as --dataset but --seed and --sequences) trains beside "
                  "--dataset's train split; validation stays on --dataset (repeatable)");
  cmd->add_option("--rotation-max-deg", a->o.input.rotation_max_deg,
                  "augmentation: rotate each input about z by U(-r, r) degrees")->capture_default_str();
  cmd->add_flag("--quiet", a->quiet, "no progress line");
  cmd->callback([a, cmd] { RunTrainVtm(*a, *cmd); });
}

// ---------------------------------------------------------------- refold eval estimation

void AddEvalEstimation(CLI::App& app) {
  CLI::App* ev = Group(app, "eval", "Reproduce an experiment of the paper");
  auto* cmd = ev->add_subcommand(
      "estimation", "Tables I and II: mesh estimation error and time (mu and refined), main set "
                    "and first step, test and train, material sets; Fig. 6 examples");
  struct Args {
    eval::EstimationEvalOptions eval;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  eval::EstimationEvalOptions& e = a->eval;
  RefineOptions& refine = e.estimator.tracker.refine;
  cmd->add_option("--model", e.model, "VtM model folder")->required();
  cmd->add_option("--dataset", e.dataset, "dataset with test and train splits")->required();
  cmd->add_option("--materials", e.materials,
                  "single-step material test sets (datasets; named by their meta.json material)");
  cmd->add_option("--every", e.every, "evaluate every K-th frame of each sequence (paper: 1)");
  cmd->add_option("--sequences", e.sequences, "sequences per split (paper: 100)");
  cmd->add_option("--examples", e.examples, "Fig. 6 example rows");
  cmd->add_flag("--per-frame", e.per_frame,
                "also write OUT-frames.csv: one row per evaluated frame (set, split, sequence, "
                "frame, its manipulation and span, hands holding, visible vertices, mu and "
                "refined error)");
  cmd->add_option("--out", a->out, "report path prefix: writes OUT.md, OUT.json, OUT-fig6.png")
      ->required();
  const std::string tuning = "Refinement (paper defaults)";
  cmd->add_option("--spring-weight", refine.spring_weight,
                  "weight of the spring energy, >= 0")
      ->check(CLI::NonNegativeNumber)
      ->group(tuning)->capture_default_str();
  cmd->add_option("--up-weight", refine.up_weight, "weight of the upward bias, >= 0")
      ->check(CLI::NonNegativeNumber)
      ->group(tuning)->capture_default_str();
  cmd->add_option("--refine-step", refine.step, "sign-descent step, normalized units, > 0")
      ->check(CLI::PositiveNumber)
      ->group(tuning)->capture_default_str();
  cmd->add_option("--refine-iterations", refine.max_iterations, "at most this many steps, >= 0")
      ->check(CLI::Range(0, 100000))
      ->group(tuning)->capture_default_str();
  cmd->add_option("--restart-distance", e.estimator.tracker.restart_distance,
                  "warm start from the previous frame's result only below this mean distance "
                  "to mu, cloth lengths (0: never)")
      ->check(CLI::NonNegativeNumber)
      ->group(tuning)->capture_default_str();
  cmd->callback([a] {
    std::string prefix = a->out;
    for (const char* ext : {".md", ".json"})
      if (prefix.size() > 5 && fs::path(prefix).extension() == ext) prefix = fs::path(prefix).replace_extension("").string();
    EnsureParentDirectory(prefix);  // before the long work
    eval::EstimationReport report = eval::RunEstimationEval(a->eval);
    eval::WriteEstimationReport(&report, prefix);
    std::cout << report.markdown;
  });
}

// ---------------------------------------------------------------- refold bench estimate

Summary TimeIt(int reps, const std::function<void()>& fn) {
  std::vector<double> ms;
  fn();  // warm-up
  for (int i = 0; i < reps; ++i) {
    Stopwatch t0;
    fn();
    ms.push_back(t0.Milliseconds());
  }
  return Summarize(ms);
}

void AddBenchEstimate(CLI::App& app) {
  CLI::App* bench = Group(app, "bench", "Measure speed on this machine");
  auto* cmd = bench->add_subcommand(
      "estimate", "VtM forward at batch 1 (compact, conv and paper presets) and refinement time");
  auto json = std::make_shared<bool>(false);
  auto reps = std::make_shared<int>(50);
  auto skip_paper = std::make_shared<bool>(false);
  auto model = std::make_shared<std::string>();
  cmd->add_flag("--json", *json, "print JSON");
  cmd->add_option("--reps", *reps, "repetitions per measurement");
  cmd->add_flag("--skip-paper", *skip_paper, "skip the paper preset (840 MB of weights)");
  cmd->add_option("--model", *model, "also time this trained model folder");
  cmd->callback([=] {
    if (*reps < 1) throw InputError("--reps must be >= 1");
    nn::ThreadingPlan plan = nn::ApplyThreadingPolicy();
    // a typical input: a half-folded cloth seen from the default camera
    Points mesh = FlatCloth();
    for (int v = 0; v < kVertices; ++v) {
      const double x = mesh(v, 0), r = 0.015;
      if (x <= 0) continue;
      if (x < M_PI * r) {
        mesh(v, 0) = static_cast<float>(r * std::sin(x / r));
        mesh(v, 2) = static_cast<float>(r * (1 - std::cos(x / r)));
      } else {
        mesh(v, 0) = static_cast<float>(-(x - M_PI * r));
        mesh(v, 2) = static_cast<float>(2 * r);
      }
    }
    perception::TrainingInput input =
        perception::SynthesizeTrainingInput(mesh, {}, 7, perception::TrainingInputOptions{});
    nlohmann::json j;
    j["threads"] = plan.ToString();
    j["occupied_voxels"] = input.voxels.Occupied();
    auto forward = [&](const VtmModel& m, const std::string& key) {
      Summary s = TimeIt(*reps, [&] { m.Predict(input.voxels); });
      j[key] = ToJson(s);
      j[key]["parameters"] = m.config().ParameterCount();
    };
    torch::manual_seed(1);
    forward(VtmModel(VtmNet(VtmConfig::Compact())), "compact_forward_ms");
    forward(VtmModel(VtmNet(VtmConfig::Conv())), "conv_forward_ms");
    if (!*skip_paper) forward(VtmModel(VtmNet(VtmConfig::Paper())), "paper_forward_ms");
    if (!model->empty()) forward(VtmModel::Load(*model), "model_forward_ms");
    // refinement from mu of a noisy estimate of the same cloth (normalized frame)
    GaussianMesh e;
    e.mu = input.frame.ToNormalized(mesh);
    e.sigma = Points::Constant(kVertices, 3, 0.05f);
    Rng rng(3);
    for (int v = 0; v < kVertices; ++v)
      for (int c = 0; c < 3; ++c) {
        e.mu(v, c) += static_cast<float>(rng.Normal(0, 0.01));
        e.sigma(v, c) += static_cast<float>(rng.Uniform(0, 0.3));
      }
    Refiner refiner;
    int iterations = 0;
    Summary rs = TimeIt(*reps, [&] {
      Points m = e.mu;
      iterations = refiner.Refine(e, &m).iterations;
    });
    j["refinement_ms"] = ToJson(rs);
    j["refinement_iterations"] = iterations;
    if (*json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    auto line = [&](const std::string& key, const std::string& label) {
      if (!j.contains(key)) return;
      std::printf("%-28s mean %8.3f ms  median %8.3f ms  (st.dev. %.3f, %d reps)\n", label.c_str(),
                  j[key]["mean"].get<double>(), j[key]["median"].get<double>(),
                  j[key]["std"].get<double>(), *reps);
    };
    std::printf("# %s; %d occupied voxels\n", plan.ToString().c_str(), input.voxels.Occupied());
    line("compact_forward_ms", "VtM compact forward (b=1)");
    line("paper_forward_ms", "VtM paper forward (b=1)");
    line("model_forward_ms", "VtM --model forward (b=1)");
    line("refinement_ms", "refinement");
    std::printf("# refinement: %d iterations (stabilization rule)\n", iterations);
  });
}

CommandRegistrar reg_estimate(40, AddEstimate);
CommandRegistrar reg_train(41, AddTrainVtm);
CommandRegistrar reg_eval(42, AddEvalEstimation);
CommandRegistrar reg_bench(43, AddBenchEstimate);

}  // namespace
}  // namespace refold::cli
