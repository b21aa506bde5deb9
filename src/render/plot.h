#pragma once
// Line plots on log-log axes (OpenCV), for learning curves: validation error against samples
// seen, where a power law is a straight line and a flattening curve shows where it stops.

#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

namespace refold::render {

struct PlotSeries {
  std::string label;
  cv::Scalar color = cv::Scalar(200, 80, 0);  ///< BGR
  std::vector<std::pair<double, double>> points;  ///< (x, y); points with x or y <= 0 are skipped
};

/// A log-log line plot of the series with decade grid lines; std::invalid_argument when no
/// series has a positive point.
cv::Mat PlotLogLog(const std::vector<PlotSeries>& series, const std::string& x_label,
                   const std::string& y_label, const std::string& title);

/// Two columns of a CSV file with a header row, as (x, y) points; InputError naming the file
/// and the problem (missing file or column, a non-number).
std::vector<std::pair<double, double>> ReadCsvColumns(const std::string& path,
                                                      const std::string& x_column,
                                                      const std::string& y_column);

}  // namespace refold::render
