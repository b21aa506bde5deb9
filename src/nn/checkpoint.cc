#include "nn/checkpoint.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace refold::nn {
namespace fs = std::filesystem;

namespace {

std::string ShapeString(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

void SaveInto(const torch::nn::Module& module, torch::serialize::OutputArchive& ar) {
  for (const auto& p : module.named_parameters(/*recurse=*/false)) {
    ar.write(p.key(), p.value().detach());
  }
  for (const auto& b : module.named_buffers(/*recurse=*/false)) {
    ar.write(b.key(), b.value(), /*is_buffer=*/true);
  }
  for (const auto& c : module.named_children()) {
    torch::serialize::OutputArchive child;
    SaveInto(*c.value(), child);
    ar.write(c.key(), child);
  }
}

// Loads with checks: LibTorch's own Module::load silently resizes tensors to the archive's.
void LoadInto(torch::nn::Module& module, torch::serialize::InputArchive& ar,
              const std::string& prefix, const std::string& what) {
  torch::NoGradGuard no_grad;
  auto load_one = [&](const std::string& key, torch::Tensor& target, bool buffer) {
    torch::Tensor t;
    if (!ar.try_read(key, t, buffer)) {
      throw InputError(what + ": tensor " + prefix + key +
                       " is missing (the config does not match the weights)");
    }
    if (t.sizes() != target.sizes()) {
      throw InputError(what + ": tensor " + prefix + key + " has shape " + ShapeString(t) +
                       ", the config expects " + ShapeString(target) +
                       " (the config does not match the weights)");
    }
    target.copy_(t.to(target.dtype()));
  };
  for (auto& p : module.named_parameters(false)) load_one(p.key(), p.value(), false);
  for (auto& b : module.named_buffers(false)) load_one(b.key(), b.value(), true);
  for (auto& c : module.named_children()) {
    torch::serialize::InputArchive child;
    if (!ar.try_read(c.key(), child)) {
      throw InputError(what + ": submodule " + prefix + c.key() +
                       " is missing (the config does not match the weights)");
    }
    LoadInto(*c.value(), child, prefix + c.key() + ".", what);
  }
}

}  // namespace

std::string Fnv1a64Hex(const std::string& bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void CheckWeightsFit(const std::string& dir, double parameters, int bytes_per_parameter,
                     bool at_least) {
  std::error_code ec;
  const double bytes = static_cast<double>(fs::file_size(dir + "/model.pt", ec));
  if (ec || parameters * bytes_per_parameter > bytes) {
    throw InputError("model " + dir + ": model.json's config needs " +
                     (at_least ? "at least " : "") +
                     std::to_string(static_cast<long long>(parameters)) +
                     " parameters, more than model.pt's " +
                     std::to_string(static_cast<long long>(bytes)) + " bytes hold");
  }
}

void SaveModuleArchive(const std::string& path, const torch::nn::Module& module) {
  AtomicWrite(path, [&](const std::string& tmp) {
    torch::serialize::OutputArchive ar;
    SaveInto(module, ar);
    // through a stream: a file name would name the archive's records after the temporary
    // file, so the same weights would give different bytes on every save
    std::ofstream out(tmp, std::ios::binary);
    try {
      ar.save_to(out);
    } catch (const c10::Error& e) {
      throw InputError("cannot write " + path + ": " + e.what_without_backtrace());
    }
    out.close();
    if (!out) throw InputError("cannot write " + path + ": " + std::strerror(errno));
  });
}

void LoadModuleArchive(const std::string& path, torch::nn::Module& module) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": no such file");
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path);
  } catch (const c10::Error& e) {
    throw InputError(path + ": not a readable LibTorch archive (truncated or foreign file)");
  }
  try {
    LoadInto(module, ar, "", path);
  } catch (const c10::Error& e) {
    throw InputError(path + ": cannot read weights: " + e.what_without_backtrace());
  }
}

void SaveModel(const std::string& dir, const torch::nn::Module& module, const ModelInfo& info) {
  EnsureDirectory(dir);
  std::string pt = (fs::path(dir) / "model.pt").string();
  SaveModuleArchive(pt, module);
  std::string bytes = ReadFileBytes(pt);
  nlohmann::json j;
  j["format"] = "refold-model";
  j["format_version"] = kModelFormatVersion;
  j["kind"] = info.kind;
  j["config"] = info.config;
  j["normalization"] = info.normalization;
  j["dataset_id"] = info.dataset_id;
  j["training"] = info.training;
  j["weights_bytes"] = bytes.size();
  j["weights_fnv1a64"] = Fnv1a64Hex(bytes);
  AtomicWriteString((fs::path(dir) / "model.json").string(), j.dump(2) + "\n");
}

// Bounds of a model folder (docs/reliability.md): the paper's VtM is 420 MB in float16.
constexpr uint64_t kMaxModelJsonBytes = 16ull << 20;
constexpr uint64_t kMaxModelPtBytes = 1ull << 30;

ModelInfo ReadModelInfo(const std::string& dir, const std::string& kind) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("model " + dir + ": no such directory");
  std::string jpath = (fs::path(dir) / "model.json").string();
  std::string pt = (fs::path(dir) / "model.pt").string();
  if (!fs::is_regular_file(jpath, ec)) throw InputError("model " + dir + ": model.json is missing");
  if (!fs::is_regular_file(pt, ec)) throw InputError("model " + dir + ": model.pt is missing");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadInputFile(jpath, kMaxModelJsonBytes, "model.json"));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(jpath + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  ModelInfo info;
  try {
    if (!j.is_object() || j.value("format", "") != "refold-model") {
      throw InputError(jpath + ": not a refold model description");
    }
    int version = j.at("format_version").get<int>();
    if (version != kModelFormatVersion) {
      throw InputError(jpath + ": format version " + std::to_string(version) + ", expected " +
                       std::to_string(kModelFormatVersion));
    }
    info.kind = j.at("kind").get<std::string>();
    if (!kind.empty() && info.kind != kind) {
      throw InputError("model " + dir + ": is a '" + info.kind + "' model, expected '" + kind +
                       "'");
    }
    info.config = j.value("config", nlohmann::json::object());
    info.normalization = j.value("normalization", nlohmann::json::object());
    info.dataset_id = j.value("dataset_id", "");
    info.training = j.value("training", nlohmann::json::object());
    auto bytes = ReadInputFile(pt, kMaxModelPtBytes, "model.pt");
    // compared as double: get<size_t>() of a negative or huge field is no size
    if (static_cast<double>(bytes.size()) != j.at("weights_bytes").get<double>()) {
      throw InputError(pt + ": " + std::to_string(bytes.size()) + " bytes, model.json records " +
                       j.at("weights_bytes").dump() +
                       " (truncated or replaced)");
    }
    if (Fnv1a64Hex(bytes) != j.at("weights_fnv1a64").get<std::string>()) {
      throw InputError(pt + ": contents do not match the hash in model.json (corrupt or replaced)");
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(jpath + ": missing or malformed field (" + std::string(e.what()) + ")");
  }
  return info;
}

void LoadWeights(const std::string& dir, torch::nn::Module& module) {
  LoadModuleArchive((fs::path(dir) / "model.pt").string(), module);
}

}  // namespace refold::nn
