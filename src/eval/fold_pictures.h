#pragma once
// The pictures of a fold run: the Fig. 7 plot of the predicted error at each check and a
// filmstrip of the cloth (OpenCV images; `refold fold`, `refold demo`).

#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/grid.h"
#include "correct/controller.h"

namespace refold::eval {

/// One curve of the Fig. 7 plot: NormalizedMse(prediction, goal) at each check.
struct ErrorSeries {
  std::string label;
  cv::Scalar color;
  bool dashed = false;
  std::vector<std::pair<int, double>> points;  ///< (frame, predicted MSE)
};
ErrorSeries SeriesOf(const correct::FoldResult& r, const std::string& label, const cv::Scalar& color,
                     bool dashed);
/// Line plot (OpenCV) of the series against the manipulation frame, with the trigger threshold.
cv::Mat PlotErrors(const std::vector<ErrorSeries>& series, double threshold,
                   const std::string& title);
/// Top-down/lateral panels of up to `count` snapshots of `r` and the goal, tiled in a row.
cv::Mat Filmstrip(const correct::FoldResult& r, const Points& goal, int count, const std::string& title);

}  // namespace refold::eval
