#pragma once
// Model folders (DESIGN.md "Files"): `model.pt` (a LibTorch archive of a module's parameters and
// buffers) + `model.json` (kind, config, normalization, dataset id, training summary, and the
// size and FNV-1a hash of model.pt so a truncated, replaced or foreign archive is caught before
// LibTorch reads it). Both files are written atomically (temp + rename), model.pt first.

#include <torch/torch.h>

#include <nlohmann/json.hpp>
#include <string>

namespace refold::nn {

constexpr int kModelFormatVersion = 1;

/// The sidecar of a model folder. `kind` names the net ("predictor", "vtm"); `config` is the
/// net's config struct as JSON (it must rebuild the same module); the rest is free-form.
struct ModelInfo {
  std::string kind;
  nlohmann::json config = nlohmann::json::object();
  nlohmann::json normalization = nlohmann::json::object();
  std::string dataset_id;
  nlohmann::json training = nlohmann::json::object();  ///< epochs, losses, time, ...
};

/// Writes `dir`/model.pt and `dir`/model.json (creating `dir`). Throws InputError when `dir`
/// cannot be created or written.
void SaveModel(const std::string& dir, const torch::nn::Module& module, const ModelInfo& info);

/// Reads and checks `dir`/model.json: present, valid JSON, format version, kind == `kind`
/// (when not empty), and model.pt present with the recorded size and hash. Throws InputError
/// naming the file and the problem.
ModelInfo ReadModelInfo(const std::string& dir, const std::string& kind = "");

/// Refuses, before a net is built, a model.json whose config asks for more weights than
/// DIR/model.pt can hold: `parameters` (at least that many when `at_least`) of
/// `bytes_per_parameter` each. InputError naming the folder otherwise.
void CheckWeightsFit(const std::string& dir, double parameters, int bytes_per_parameter,
                     bool at_least);

/// Loads `dir`/model.pt into `module`, whose parameters and buffers must match the archive's
/// names and shapes exactly (a config that does not fit the weights is an InputError naming
/// the first mismatching tensor). Values are converted to the module's dtype.
void LoadWeights(const std::string& dir, torch::nn::Module& module);

/// Archive a module's parameters and buffers to `path` atomically / read them back with the
/// same checks as LoadWeights (`what` names the file in errors).
void SaveModuleArchive(const std::string& path, const torch::nn::Module& module);
void LoadModuleArchive(const std::string& path, torch::nn::Module& module);

/// 64-bit FNV-1a of a byte string, as hex (model.json's "weights_fnv1a64").
std::string Fnv1a64Hex(const std::string& bytes);

}  // namespace refold::nn
