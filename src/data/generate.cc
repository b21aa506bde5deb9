#include "data/generate.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/normalize.h"
#include "sim/run.h"
#include "sim/state.h"

namespace refold::data {
namespace fs = std::filesystem;
namespace {

nlohmann::json ConfigOf(const nlohmann::json& meta) {
  nlohmann::json c = nlohmann::json::object();
  for (const std::string& k : ConfigKeys()) {
    if (meta.contains(k)) c[k] = meta[k];
  }
  return c;
}

std::string MetaPath(const std::string& dir) { return (fs::path(dir) / "meta.json").string(); }

void WriteMeta(const std::string& dir, const nlohmann::json& meta) {
  AtomicWriteString(MetaPath(dir), meta.dump(2) + "\n");
}

// Removes temporary part files left by killed runs (their process is gone).
void RemoveStaleTemporaries(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::string name = e.path().filename().string();
    if (name.rfind(".part-", 0) != 0) continue;
    size_t t = name.find(".tmp.");
    if (t == std::string::npos) continue;
    long pid = std::strtol(name.c_str() + t + 5, nullptr, 10);
    if (pid > 0 && pid != getpid() && kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      fs::remove(e.path(), ec);
    }
  }
}

// Holds an exclusive lock on DIR/.generate-I-of-N.lock for its lifetime, so a second run of the
// same shard into the same folder is refused instead of doing all the work twice (other shards
// may share the folder). The kernel drops the lock when the process ends, killed or not; the
// file is removed when the run ends (a run that opens it just after finds the parts complete).
class ShardLock {
 public:
  ShardLock(const std::string& dir, int shard, int shards) {
    const std::string path = (fs::path(dir) / (".generate-" + std::to_string(shard) + "-of-" +
                                               std::to_string(shards) + ".lock"))
                                 .string();
    path_ = path;
    fd_ = open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd_ < 0) throw InputError("cannot create " + path + ": " + std::strerror(errno));
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      close(fd_);
      throw InputError(dir + ": another refold generate is writing" +
                       (shards > 1 ? " shard " + std::to_string(shard) + "/" +
                                         std::to_string(shards) + " of"
                                   : std::string()) +
                       " this dataset");
    }
  }
  ~ShardLock() {
    unlink(path_.c_str());
    close(fd_);
  }
  ShardLock(const ShardLock&) = delete;
  ShardLock& operator=(const ShardLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

// Creates `dir` with meta.json, or checks that it holds the same configuration.
void PrepareDirectory(const std::string& dir, const nlohmann::json& meta) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw InputError(dir + ": exists and is not a directory");
  }
  if (fs::exists(MetaPath(dir), ec)) {
    nlohmann::json old = ReadMeta(dir);
    std::string key = ConfigDifference(ConfigOf(old), ConfigOf(meta));
    if (!key.empty()) {
      std::string a = old.contains(key) ? old[key].dump() : "absent";
      std::string b = meta.contains(key) ? meta[key].dump() : "absent";
      if (a.size() > 80) a = a.substr(0, 77) + "...";
      if (b.size() > 80) b = b.substr(0, 77) + "...";
      throw InputError(dir + " holds a dataset of another configuration (" + key + ": " + a +
                       " there, " + b + " here); use another --out or the same options");
    }
    return;
  }
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec)) {
    throw InputError(dir + ": exists, is not empty and has no meta.json; refusing to write a "
                           "dataset there");
  }
  EnsureDirectory(dir);
  nlohmann::json m = meta;
  m["complete"] = false;
  WriteMeta(dir, m);
}

}  // namespace

void GenerateOptions::Validate() const {
  auto fail = [](const std::string& s) { throw std::invalid_argument("GenerateOptions." + s); };
  // 1,000 sequences are 5.6 GB: a million is past any disk, and the part scan grows with it
  if (sequences < 1 || sequences > 1000000) fail("sequences must be in [1, 1000000]");
  if (manipulations_per_sequence < 1) fail("manipulations_per_sequence must be >= 1");
  if (!(min_displacement >= 0) || !(max_displacement >= min_displacement) ||
      !(max_displacement <= manip::kMaxDisplacement)) {
    fail(
        "max_displacement must be <= " + std::to_string(static_cast<int>(manip::kMaxDisplacement)) +
        " and >= GenerateOptions.min_displacement >= 0");
  }
  if (!std::isnan(friction) && !(friction >= 0 && std::isfinite(friction))) {
    fail("friction must be >= 0 (or NaN for the material's)");
  }
  if (!(speed > 0) || !std::isfinite(speed)) fail("speed must be > 0 (m/s)");
  if (!(arc_height > 0 && arc_height <= 1)) fail("arc_height must be in (0, 1]");
  if (!(max_strain > 0) || !std::isfinite(max_strain)) fail("max_strain must be > 0");
  if (max_attempts < 1) fail("max_attempts must be >= 1");
  if (sequences_per_part < 1) fail("sequences_per_part must be >= 1");
  if (deflate < 0 || deflate > 9) fail("deflate must be in [0, 9]");
  corners.Validate();
  sim.Validate();
}

nlohmann::json GenerateOptions::Meta() const {
  sim::Model model = GenerationModel(*this);  // resolves the material and the friction
  nlohmann::json g;
  g["manipulations_per_sequence"] = manipulations_per_sequence;
  g["hands"] = "each block of 3 manipulations is a random permutation of {1, 2, 2} hands";
  g["displacement"] = {{"direction", "uniform"},
                       {"length", "uniform"},
                       {"min", min_displacement},
                       {"max", max_displacement},
                       {"unit", "normalized (1.4 per cloth side)"}};
  g["speed"] = speed;
  g["arc_height"] = arc_height;
  g["settle_frames"] = kSettleFrames;
  g["max_strain"] = max_strain;
  g["max_attempts"] = max_attempts;
  g["deflate"] = deflate;
  g["corners"] = {{"pixel", corners.pixel},
                  {"max_corners", corners.max_corners},
                  {"quality", corners.quality},
                  {"min_distance", corners.min_distance},
                  {"block_size", corners.block_size},
                  {"convex_radius", corners.convex_radius},
                  {"max_fill", corners.max_fill},
                  {"vertex_radius", corners.vertex_radius},
                  {"snap_pixels", corners.snap_pixels}};
  g["sim"] = {{"substeps", sim.substeps},
              {"gravity", sim.gravity},
              {"thickness", sim.thickness},
              {"self_collision", sim.self_collision},
              {"collision_margin", sim.collision_margin},
              {"cloth_friction", model.cloth_mu_k},
              {"static_friction_factor", sim.static_friction_factor},
              {"tether_slack", sim.tether_slack},
              {"bending", sim::BendingModelName(sim.bending)},
              {"bend_iterations", sim.bend_iterations},
              {"max_speed", sim.max_speed}};
  if (sim.strain_limit > 0) g["sim"]["strain_limit"] = sim.strain_limit;
  const sim::Material& mat = model.material;
  g["material_parameters"] = {{"density", mat.density},
                              {"stretch_compliance", mat.stretch_compliance},
                              {"shear_compliance", mat.shear_compliance},
                              {"bending_stiffness", mat.bending_stiffness},
                              {"damping", mat.damping}};
  nlohmann::json m;
  m["format"] = "refold-dataset";
  m["format_version"] = kDatasetFormatVersion;
  m["grid"] = kGrid;
  m["cloth_side"] = sim.cloth_side;
  m["frame_time"] = sim.frame_time;
  m["material"] = material;
  m["friction"] = model.table_mu_k;
  m["seed"] = seed;
  m["sequences"] = sequences;
  m["sequences_per_part"] = sequences_per_part;
  m["generator"] = g;
  m["project_version"] = REFOLD_VERSION;
  m["splits"] = MakeSplits(sequences, test_only);
  return m;
}

sim::Model GenerationModel(const GenerateOptions& options) {
  sim::SimOptions sim = options.sim;
  if (!std::isnan(options.friction)) sim.table_friction = options.friction;
  return sim::BuildModel(sim::Material::Named(options.material), sim);
}

std::vector<int> DrawHandCounts(int manipulations, Rng* rng) {
  std::vector<int> hands;
  while (static_cast<int>(hands.size()) < manipulations) {
    int single = static_cast<int>(rng->Below(3));  // position of the single-handed one
    for (int i = 0; i < 3 && static_cast<int>(hands.size()) < manipulations; ++i) {
      hands.push_back(i == single ? 1 : 2);
    }
  }
  return hands;
}

bool DrawManipulation(const Points& mesh, int hands, const GenerateOptions& options, Rng* rng,
                      manip::Manipulation* m, std::array<int, 2>* vertices) {
  std::vector<Corner> corners = ConvexCorners(mesh, options.corners);
  // always consume the same draws, so a redraw's randomness does not depend on the corner count
  uint64_t a = rng->NextU64(), b = rng->NextU64();
  double angle = 2.0 * M_PI * rng->Uniform();
  double length = rng->Uniform(options.min_displacement, options.max_displacement);
  if (static_cast<int>(corners.size()) < hands) return false;
  size_t n = corners.size();
  size_t i = a % n;
  *vertices = {corners[i].vertex, -1};
  *m = manip::Manipulation{};
  m->g1 = Geodesic(corners[i].vertex);
  if (hands == 2) {
    size_t j = (i + 1 + b % (n - 1)) % n;  // a different corner
    (*vertices)[1] = corners[j].vertex;
    m->g2 = Geodesic(corners[j].vertex);
  }
  m->d = length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
  return true;
}

GeneratedSequence GenerateSequence(const sim::Model& model, const GenerateOptions& options, int k) {
  Rng rng(options.seed, static_cast<uint64_t>(k));
  GeneratedSequence out;
  std::vector<int> hands = DrawHandCounts(options.manipulations_per_sequence, &rng);
  sim::State state = sim::StateFromMesh(model, FlatCloth(options.sim.cloth_side));
  sim::RunOptions run;
  run.arc.speed = options.speed;
  run.arc.height_scale = options.arc_height;
  run.arc.frame_time = options.sim.frame_time;
  run.max_strain = options.max_strain;
  std::map<std::string, long> redraws = {{"diverged", 0}, {"impossible", 0}, {"overstretched", 0}};
  nlohmann::json motion_frames = nlohmann::json::array(), strains = nlohmann::json::array();
  for (int j = 0; j < options.manipulations_per_sequence; ++j) {
    bool done = false;
    std::string last_problem;
    for (int attempt = 0; attempt < options.max_attempts && !done; ++attempt) {
      manip::Manipulation m;
      std::array<int, 2> vertices;
      Points mesh = state.Positions();
      if (!DrawManipulation(mesh, hands[j], options, &rng, &m, &vertices)) {
        ++redraws["impossible"];
        last_problem = "too few convex corners";
        continue;
      }
      sim::State trial = state;
      Sequence local;
      sim::RunResult r;
      try {
        r = sim::RunManipulation(model, m, run, &trial, &local);
      } catch (const ComputeError& e) {
        ++redraws["diverged"];
        last_problem = e.what();
        continue;
      } catch (const InputError& e) {
        ++redraws["impossible"];
        last_problem = e.what();
        continue;
      }
      if (r.overstretched) {
        ++redraws["overstretched"];
        last_problem = r.message;
        continue;
      }
      state = std::move(trial);
      AppendSequence(std::move(local), &out.sequence);
      motion_frames.push_back(r.motion_frames);
      strains.push_back(r.max_strain);
      out.stats.motion_frames += r.motion_frames;
      (hands[j] == 2 ? out.stats.dual_handed : out.stats.single_handed)++;
      done = true;
    }
    if (!done) {
      throw ComputeError("sequence " + std::to_string(k) + ": manipulation " + std::to_string(j) +
                         " failed " + std::to_string(options.max_attempts) +
                         " draws (last: " + last_problem + ")");
    }
  }
  out.stats.sequences = 1;
  out.stats.frames = out.sequence.frames();
  out.stats.manipulations = out.sequence.manipulation_count();
  out.stats.redraws = redraws;
  nlohmann::json rj = nlohmann::json::object();
  for (const auto& [key, v] : redraws) rj[key] = v;
  out.meta = {{"redraws", rj}, {"motion_frames", motion_frames}, {"max_strain", strains},
              {"hands", hands}};
  return out;
}

void GenerateControl::Validate() const {
  if (jobs < 1) throw InputError("--jobs must be >= 1, got " + std::to_string(jobs));
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count) {
    throw InputError("--shard " + std::to_string(shard_index) + "/" + std::to_string(shard_count) +
                     " is out of range (I/N needs 0 <= I < N)");
  }
}

namespace {

// The sequences still to simulate: those of the parts this shard owns that are not on disk yet.
// A part on disk of another configuration is an error: parts are never overwritten.
std::vector<int> SequencesToGenerate(const std::string& dir, const GenerateOptions& options,
                                     const GenerateControl& control, const nlohmann::json& config,
                                     GenerateSummary* summary) {
  const int per_part = options.sequences_per_part;
  const int parts = PartCount(options.sequences, per_part);
  std::vector<int> ids;
  for (int p = control.shard_index; p < parts; p += control.shard_count) {
    std::string path = PartPath(dir, p);
    std::error_code ec;
    if (fs::exists(path, ec)) {
      nlohmann::json info = ReadPartInfo(path);  // throws on a corrupt part: never overwrite
      if (!ConfigDifference(info["config"], config).empty() || info["part"] != p) {
        throw InputError(path + ": belongs to another configuration; remove it or use another "
                                "--out");
      }
      ++summary->parts_skipped;
      continue;
    }
    for (int k = p * per_part; k < std::min(options.sequences, (p + 1) * per_part); ++k) {
      ids.push_back(k);
    }
  }
  return ids;
}

// Called on the calling thread with each simulated sequence, in id order: its index in ids,
// the sequence and its simulation seconds. Returns false to stop.
using ConsumeSequence = std::function<bool(size_t, GeneratedSequence&&, double)>;

// Workers simulate ids[] (claimed one at a time, at most 2 * jobs ahead of the consumer); this
// thread hands them to `consume` in order, so what is written does not depend on `jobs`.
// Rethrows the first error of a worker or of `consume` after every worker has stopped.
void SimulateInOrder(const sim::Model& model, const GenerateOptions& options,
                     const std::vector<int>& ids, int jobs, const ConsumeSequence& consume) {
  const size_t window = static_cast<size_t>(2 * jobs);
  std::mutex mu;
  std::condition_variable cv;
  size_t next_claim = 0, next_write = 0;
  std::map<size_t, std::pair<GeneratedSequence, double>> ready;
  std::exception_ptr error;
  bool stop = false;

  auto worker = [&] {
    while (true) {
      size_t idx;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return stop || next_claim >= ids.size() ||
                                   next_claim < next_write + window; });
        if (stop || next_claim >= ids.size()) return;
        idx = next_claim++;
      }
      try {
        Stopwatch s0;
        GeneratedSequence g = GenerateSequence(model, options, ids[idx]);
        const double seconds = s0.Seconds();
        std::lock_guard<std::mutex> lock(mu);
        ready.emplace(idx, std::make_pair(std::move(g), seconds));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        stop = true;
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> threads;
  const int nthreads = std::min<int>(jobs, std::max<size_t>(1, ids.size()));
  for (int t = 0; t < nthreads && !ids.empty(); ++t) threads.emplace_back(worker);

  try {
    for (size_t idx = 0; idx < ids.size(); ++idx) {
      std::pair<GeneratedSequence, double> g;
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return error || ready.count(idx); });
        if (error) break;
        g = std::move(ready[idx]);
        ready.erase(idx);
      }
      const bool go_on = consume(idx, std::move(g.first), g.second);
      {
        std::lock_guard<std::mutex> lock(mu);
        next_write = idx + 1;
        if (!go_on) stop = true;
      }
      cv.notify_all();
      if (!go_on) break;
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(mu);
    if (!error) error = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    stop = true;
  }
  cv.notify_all();
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace

GenerateSummary Generate(const GenerateOptions& options, const std::string& dir,
                         const GenerateControl& control) {
  Stopwatch t0;
  options.Validate();
  control.Validate();
  nlohmann::json meta = options.Meta();
  PrepareDirectory(dir, meta);
  const ShardLock lock(dir, control.shard_index, control.shard_count);
  RemoveStaleTemporaries(dir);
  sim::Model model = GenerationModel(options);
  const nlohmann::json config = ConfigOf(meta);
  const int per_part = options.sequences_per_part;

  GenerateSummary summary;
  const std::vector<int> ids = SequencesToGenerate(dir, options, control, config, &summary);
  // an unfinished part's temporary file is removed when the writer goes, also on an error
  std::unique_ptr<PartWriter> writer;
  SimulateInOrder(model, options, ids, control.jobs,
                  [&](size_t idx, GeneratedSequence&& g, double sim_s) {
    const int k = ids[idx];
    const int first = k / per_part * per_part;
    const int last = std::min(options.sequences, first + per_part);
    if (!writer) writer = std::make_unique<PartWriter>(dir, k / per_part, first, last - first, config);
    writer->Add(g.sequence, g.meta, g.stats);
    summary.sequences_written++;
    summary.frames_written += g.stats.frames;
    summary.sim_s += sim_s;
    if (k + 1 == last) {  // the part's last sequence
      writer->Finish();
      writer.reset();
      summary.parts_written++;
    }
    if (control.progress) {
      control.progress(static_cast<long>(idx + 1), static_cast<long>(ids.size()),
                       summary.frames_written);
    }
    return control.stop_after_parts < 0 || summary.parts_written < control.stop_after_parts;
  });
  writer.reset();
  summary.complete = FinalizeDataset(dir);
  summary.wall_s = t0.Seconds();
  return summary;
}

bool FinalizeDataset(const std::string& dir) {
  nlohmann::json meta = ReadMeta(dir);
  const int n = meta["sequences"].get<int>();
  const int per_part = meta["sequences_per_part"].get<int>();
  const nlohmann::json config = ConfigOf(meta);
  DatasetStats total;
  for (int p = 0; p < PartCount(n, per_part); ++p) {
    std::string path = PartPath(dir, p);
    std::error_code ec;
    if (!fs::exists(path, ec)) return false;
    nlohmann::json info = ReadPartInfo(path);
    if (!ConfigDifference(info["config"], config).empty()) {
      throw InputError(path + ": belongs to another configuration than " + dir + "/meta.json");
    }
    total.Add(DatasetStats::FromJson(info["stats"]));
  }
  nlohmann::json done = meta;
  done["stats"] = total.ToJson();
  done["complete"] = true;
  if (done != meta) WriteMeta(dir, done);
  return true;
}

void MergeDatasets(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) throw InputError("dataset merge: no input directories");
  std::vector<nlohmann::json> metas;
  for (const std::string& d : inputs) metas.push_back(ReadMeta(d));
  const nlohmann::json config = ConfigOf(metas[0]);
  for (size_t i = 1; i < inputs.size(); ++i) {
    std::string key = ConfigDifference(ConfigOf(metas[i]), config);
    if (!key.empty()) {
      throw InputError("dataset merge: " + inputs[i] + " and " + inputs[0] +
                       " have different configurations (" + key + " differs)");
    }
  }
  const int n = config["sequences"].get<int>();
  const int per_part = config["sequences_per_part"].get<int>();
  const int parts = PartCount(n, per_part);
  std::vector<std::string> source(static_cast<size_t>(parts));
  std::vector<int> missing;
  for (int p = 0; p < parts; ++p) {
    for (const std::string& d : inputs) {
      std::error_code ec;
      if (fs::exists(PartPath(d, p), ec)) {
        nlohmann::json info = ReadPartInfo(PartPath(d, p));
        if (!ConfigDifference(info["config"], config).empty()) {
          throw InputError("dataset merge: " + PartPath(d, p) + " belongs to another configuration");
        }
        source[static_cast<size_t>(p)] = PartPath(d, p);
        break;
      }
    }
    if (source[static_cast<size_t>(p)].empty()) missing.push_back(p);
  }
  if (!missing.empty()) {
    std::ostringstream s;
    s << "dataset merge: " << missing.size() << " of " << parts << " parts are in none of the "
      << "inputs (first missing: part " << missing[0] << "); finish those shards first";
    throw InputError(s.str());
  }
  PrepareDirectory(out, config);
  for (int p = 0; p < parts; ++p) {
    std::string dst = PartPath(out, p);
    std::error_code ec;
    if (fs::exists(dst, ec)) continue;
    if (fs::equivalent(source[static_cast<size_t>(p)], dst, ec)) continue;
    AtomicWrite(dst, [&](const std::string& tmp) {
      std::error_code cec;
      fs::copy_file(source[static_cast<size_t>(p)], tmp, cec);
      if (cec) throw InputError("cannot copy " + source[static_cast<size_t>(p)] + ": " + cec.message());
    });
  }
  FinalizeDataset(out);
}

}  // namespace refold::data
