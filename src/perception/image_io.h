#pragma once
// PNG I/O for RGBD frames with errors that name the file: colour 8-bit BGR, depth 16-bit
// single-channel (depth units, 0 = missing), masks 8-bit single-channel (non-zero = in).

#include <opencv2/core.hpp>
#include <string>

namespace refold::perception {

/// Throws InputError unless the file is an 8-bit 3-channel image (an 8-bit 4-channel image is
/// accepted and its alpha dropped).
cv::Mat ReadColorPng(const std::string& path);
/// Throws InputError unless the file is a 16-bit single-channel image.
cv::Mat ReadDepthPng(const std::string& path);
/// Reads a mask as 8-bit 0/255; throws InputError unless single-channel 8-bit (or 16-bit).
cv::Mat ReadMaskPng(const std::string& path);
/// Writes a PNG atomically; throws InputError when the path is not writable.
void WriteImagePng(const std::string& path, const cv::Mat& image);

}  // namespace refold::perception
