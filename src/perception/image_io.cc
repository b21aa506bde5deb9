#include "perception/image_io.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/input_file.h"

namespace refold::perception {
namespace {

// Bounds on the PNGs read (docs/reliability.md), checked on the file and on its IHDR before
// OpenCV decodes it: a 16-bit 4-channel image at the maximum decodes to 128 MiB.
constexpr uint64_t kMaxPngBytes = 256ull << 20;
constexpr uint32_t kMaxPngSide = 8192;
constexpr uint64_t kMaxPngPixels = 1ull << 24;

uint32_t BigEndian32(const std::string& b, size_t at) {
  return (static_cast<uint32_t>(static_cast<uint8_t>(b[at])) << 24) |
         (static_cast<uint32_t>(static_cast<uint8_t>(b[at + 1])) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(b[at + 2])) << 8) |
         static_cast<uint32_t>(static_cast<uint8_t>(b[at + 3]));
}

// Throws InputError unless `bytes` start with a PNG signature and an IHDR within the bounds.
void CheckPngHeader(const std::string& bytes, const std::string& path) {
  static const std::string kSignature("\x89PNG\r\n\x1a\n", 8);
  if (bytes.empty()) throw InputError(path + ": empty file, expected a PNG image");
  if (bytes.size() < 24 || bytes.compare(0, 8, kSignature) != 0 ||
      bytes.compare(12, 4, "IHDR") != 0) {
    throw InputError(path + ": not a PNG image");
  }
  const uint32_t w = BigEndian32(bytes, 16), h = BigEndian32(bytes, 20);
  if (w == 0 || h == 0 || w > kMaxPngSide || h > kMaxPngSide ||
      static_cast<uint64_t>(w) * h > kMaxPngPixels) {
    throw InputError(path + ": PNG of " + std::to_string(w) + "x" + std::to_string(h) +
                     " pixels, outside the " + std::to_string(kMaxPngSide) +
                     " pixels per side and " + std::to_string(kMaxPngPixels) +
                     " pixels in all refold reads");
  }
}

cv::Mat Read(const std::string& path) {
  const std::string bytes = ReadInputFile(path, kMaxPngBytes, "PNG image");
  CheckPngHeader(bytes, path);
  std::vector<uint8_t> buf(bytes.begin(), bytes.end());
  cv::Mat m;
  try {
    m = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) throw InputError(path + ": not a readable PNG image (corrupt or truncated?)");
  return m;
}

std::string Kind(const cv::Mat& m) {
  const int d = m.depth();
  std::string bits = d == CV_8U ? "8-bit" : d == CV_16U ? "16-bit" : d == CV_32F ? "32-bit float"
                                                                               : "other-depth";
  return bits + " " + std::to_string(m.channels()) + "-channel";
}

}  // namespace

cv::Mat ReadColorPng(const std::string& path) {
  cv::Mat m = Read(path);
  if (m.type() == CV_8UC4) cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  if (m.type() != CV_8UC3) {
    throw InputError(path + ": colour image must be 8-bit 3-channel, got " + Kind(m));
  }
  return m;
}

cv::Mat ReadDepthPng(const std::string& path) {
  cv::Mat m = Read(path);
  if (m.type() != CV_16UC1) {
    throw InputError(path + ": depth image must be 16-bit single-channel (depth units, 0 = "
                            "missing), got " + Kind(m));
  }
  return m;
}

cv::Mat ReadMaskPng(const std::string& path) {
  cv::Mat m = Read(path);
  if (m.channels() != 1 || (m.depth() != CV_8U && m.depth() != CV_16U)) {
    throw InputError(path + ": mask must be single-channel 8- or 16-bit, got " + Kind(m));
  }
  cv::Mat out = m != 0;
  return out;
}

void WriteImagePng(const std::string& path, const cv::Mat& image) {
  std::vector<uint8_t> buf;
  if (!cv::imencode(".png", image, buf)) throw InputError(path + ": could not encode PNG");
  AtomicWriteString(path, std::string(buf.begin(), buf.end()));
}

}  // namespace refold::perception
