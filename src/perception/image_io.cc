#include "perception/image_io.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace refold {
namespace {

cv::Mat Read(const std::string& path) {
  std::string bytes = ReadFileBytes(path);
  std::vector<uint8_t> buf(bytes.begin(), bytes.end());
  cv::Mat m = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(path + ": not a readable image");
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

}  // namespace refold
