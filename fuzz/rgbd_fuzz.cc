// The PNG pair and its camera, as `refold perceive` and `estimate --color --depth` read them:
// input = [u32 n][camera JSON, n bytes][u32 m][colour PNG, m bytes][depth PNG: the rest].
#include "fuzz/fuzz_input.h"
#include "perception/camera.h"
#include "perception/image_io.h"
#include "perception/segment.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace refold;
  fuzz::Parts parts(data, size);
  const std::string camera = fuzz::WriteScratch("camera.json", parts.Next());
  const std::string color = fuzz::WriteScratch("color.png", parts.Next());
  const std::string depth = fuzz::WriteScratch("depth.png", parts.Rest());
  fuzz::ExpectOnlyInputErrors([&] { perception::ReadMaskPng(color); });
  fuzz::ExpectOnlyInputErrors([&] {
    const perception::Camera c = perception::ReadCameraJson(camera);
    const cv::Mat d = perception::ReadDepthPng(depth);
    const cv::Mat k = perception::ReadColorPng(color);
    perception::CheckRgbd(k, d, c, color, depth);
  });
  return 0;
}
