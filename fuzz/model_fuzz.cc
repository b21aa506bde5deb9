// A model folder's model.json (with a fixed model.pt beside it): ReadModelInfo and the configs
// of both nets, as Predictor::Load and VtmModel::Load read them before building a net.
#include <filesystem>

#include "estimate/vtm.h"
#include "fuzz/fuzz_input.h"
#include "nn/checkpoint.h"
#include "predict/config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace refold;
  const std::string dir = fuzz::ScratchPath("model");
  std::filesystem::create_directories(dir);
  fuzz::WriteScratch("model/model.pt", reinterpret_cast<const uint8_t*>("weights"), 7);
  fuzz::WriteScratch("model/model.json", data, size);
  fuzz::ExpectOnlyInputErrors([&] {
    const nn::ModelInfo info = nn::ReadModelInfo(dir);
    fuzz::ExpectOnlyInputErrors([&] { predict::PredictorConfig::FromJson(info.config); });
    fuzz::ExpectOnlyInputErrors([&] { estimate::VtmConfig::FromJson(info.config).ParameterCount(); });
  });
  return 0;
}
