#include "nn/training.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "nn/checkpoint.h"

namespace refold::nn {
namespace fs = std::filesystem;

void TrimLogToEpoch(const std::string& path, int epochs) {
  std::ifstream in(path);
  if (!in) return;
  std::string line, kept;
  for (bool header = true; std::getline(in, line); header = false) {
    if (header || std::atoi(line.c_str()) <= epochs) kept += line + "\n";
  }
  in.close();
  AtomicWriteString(path, kept);
}

CsvLog::CsvLog(const std::string& path, const std::vector<std::string>& columns)
    : path_(path), columns_(columns.size()) {
  std::string header;
  for (size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
  std::error_code ec;
  bool exists = fs::is_regular_file(path, ec) && fs::file_size(path, ec) > 0;
  if (exists) {
    std::ifstream in(path);
    std::string first;
    std::getline(in, first);
    if (first != header) {
      throw InputError(path + ": existing log has columns '" + first + "', expected '" + header +
                       "'");
    }
  }
  out_.open(path, std::ios::app);
  if (!out_) throw InputError("cannot write " + path);
  if (!exists) out_ << header << "\n" << std::flush;
}

void CsvLog::Row(const std::vector<double>& values) {
  if (values.size() != columns_) {
    throw std::invalid_argument("CsvLog::Row: " + std::to_string(values.size()) +
                                " values for " + std::to_string(columns_) + " columns");
  }
  std::ostringstream s;
  s << std::setprecision(9);
  for (size_t i = 0; i < values.size(); ++i) s << (i ? "," : "") << values[i];
  out_ << s.str() << "\n" << std::flush;
}

void EarlyStopping::Validate() const {
  if (patience < 1) throw std::invalid_argument("EarlyStopping.patience must be >= 1");
  if (!(min_delta >= 0)) throw std::invalid_argument("EarlyStopping.min_delta must be >= 0");
}

bool EarlyStopping::Update(double loss, int epoch) {
  if (loss < best * (1.0 - min_delta)) {
    best = loss;
    best_epoch = epoch;
    since_best = 0;
    return true;
  }
  if (loss < best) {  // small improvement: keep the better weights, still count as stale
    best = loss;
    best_epoch = epoch;
    ++since_best;
    return true;
  }
  ++since_best;
  return false;
}

nlohmann::json EarlyStopping::ToJson() const {
  return {{"patience", patience},
          {"min_delta", min_delta},
          {"best", std::isfinite(best) ? nlohmann::json(best) : nlohmann::json(nullptr)},
          {"best_epoch", best_epoch},
          {"since_best", since_best}};
}

void EarlyStopping::FromJson(const nlohmann::json& j) {
  patience = j.at("patience").get<int>();
  min_delta = j.at("min_delta").get<double>();
  best = j.at("best").is_null() ? std::numeric_limits<double>::infinity()
                                : j.at("best").get<double>();
  best_epoch = j.at("best_epoch").get<int>();
  since_best = j.at("since_best").get<int>();
}

nlohmann::json TrainState::ToJson() const {
  return {{"epoch", epoch},
          {"step", step},
          {"rng_state", rng_state},
          {"stopping", stopping.ToJson()},
          {"extra", extra}};
}

TrainState TrainState::FromJson(const nlohmann::json& j) {
  TrainState s;
  s.epoch = j.at("epoch").get<int>();
  s.step = j.at("step").get<long>();
  s.rng_state = j.at("rng_state").get<uint64_t>();
  s.stopping.FromJson(j.at("stopping"));
  s.extra = j.value("extra", nlohmann::json::object());
  return s;
}

void SaveCheckpoint(const std::string& dir, const torch::nn::Module& module,
                    const torch::optim::Optimizer& optimizer, const TrainState& state) {
  EnsureDirectory(dir);
  std::string pt = (fs::path(dir) / "model.pt").string();
  std::string opt = (fs::path(dir) / "optimizer.pt").string();
  SaveModuleArchive(pt, module);
  AtomicWrite(opt, [&](const std::string& tmp) {
    torch::serialize::OutputArchive ar;
    optimizer.save(ar);
    ar.save_to(tmp);
  });
  nlohmann::json j = state.ToJson();
  j["model_fnv1a64"] = Fnv1a64Hex(ReadFileBytes(pt));
  j["optimizer_fnv1a64"] = Fnv1a64Hex(ReadFileBytes(opt));
  AtomicWriteString((fs::path(dir) / "state.json").string(), j.dump(2) + "\n");
}

bool HasCheckpoint(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(dir) / "state.json", ec);
}

TrainState LoadCheckpoint(const std::string& dir, torch::nn::Module& module,
                          torch::optim::Optimizer& optimizer) {
  std::string sj = (fs::path(dir) / "state.json").string();
  std::string pt = (fs::path(dir) / "model.pt").string();
  std::string opt = (fs::path(dir) / "optimizer.pt").string();
  if (!HasCheckpoint(dir)) throw InputError("checkpoint " + dir + ": state.json is missing");
  nlohmann::json j;
  TrainState s;
  try {
    j = nlohmann::json::parse(ReadFileBytes(sj));
    s = TrainState::FromJson(j);
    if (Fnv1a64Hex(ReadFileBytes(pt)) != j.at("model_fnv1a64").get<std::string>() ||
        Fnv1a64Hex(ReadFileBytes(opt)) != j.at("optimizer_fnv1a64").get<std::string>()) {
      throw InputError("checkpoint " + dir + ": model.pt or optimizer.pt does not match state.json");
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(sj + ": malformed (" + std::string(e.what()) + ")");
  }
  LoadModuleArchive(pt, module);
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(opt);
    optimizer.load(ar);
  } catch (const c10::Error& e) {
    throw InputError(opt + ": cannot restore the optimizer state (" +
                     e.what_without_backtrace() + ")");
  }
  return s;
}

}  // namespace refold::nn
