#pragma once
// NumPy <-> refold conversions shared by the binding files: every array a user passes is
// checked here, and a wrong shape, dtype or a non-finite value is a ValueError naming the
// argument (the CLI's one-line message style).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <array>
#include <string>
#include <vector>

#include "core/grid.h"
#include "core/sequence.h"
#include "perception/camera.h"

namespace refold::python {

namespace py = pybind11;

/// A float32 C-contiguous copy of `a` (any real dtype), or ValueError naming `what`.
py::array_t<float, py::array::c_style> FloatArray(const py::handle& a, const std::string& what);

/// Exactly `n` numbers from `a` (a point or a motion: 2 for x y, 3 for x y z, meters);
/// ValueError naming `what` for another count or, with `finite`, a NaN or infinite value.
Eigen::VectorXd ToValues(const py::handle& a, const std::string& what, int n, bool finite = true);

/// FileNotFoundError "PATH: no such WHAT" unless `path` exists.
void RequireExists(const std::string& path, const std::string& what);

/// An (N, 3) cloud or a (1024, 3) / (32, 32, 3) mesh. `mesh`: exactly the grid's vertices.
/// ValueError for another shape or a non-finite value.
Points ToPoints(const py::handle& a, const std::string& what, bool mesh);

/// A float64 C-contiguous copy of `a` (any real dtype), or ValueError naming `what`.
py::array_t<double, py::array::c_style> DoubleArray(const py::handle& a, const std::string& what);

/// Per-frame hand motions, (F, 2, 3) (or (F, 3) for one hand), meters, read in double
/// precision as the simulator plans and steps them.
std::vector<std::array<Eigen::Vector3d, 2>> ToHandMotions(const py::handle& a,
                                                          const std::string& what);

/// An array over `owner`'s buffer without a copy: `owner` (a vector, an Eigen matrix, a
/// cv::Mat) moves onto the heap and lives as long as the array (a capsule is its base).
/// `data(held)` gives the buffer of the moved owner.
template <typename T, typename Owner, typename Data>
py::array_t<T> Adopt(Owner&& owner, std::vector<py::ssize_t> shape, Data data) {
  using Held = std::decay_t<Owner>;
  auto* held = new Held(std::forward<Owner>(owner));
  py::capsule base(held, [](void* p) { delete static_cast<Held*>(p); });
  return py::array_t<T>(shape, data(*held), base);
}

/// An image as an array: (H, W) for one channel, (H, W, C) for more; T is its element type.
/// A continuous image is shared without a copy (cv::Mat counts its references).
template <typename T>
py::array_t<T> ImageToNumpy(const cv::Mat& image) {
  std::vector<py::ssize_t> shape = {image.rows, image.cols};
  if (image.channels() > 1) shape.push_back(image.channels());
  cv::Mat shared = image.isContinuous() ? image : image.clone();
  return Adopt<T>(std::move(shared), shape, [](cv::Mat& m) { return m.ptr<T>(); });
}

/// OpenCV's BGR colour image as (H, W, 3) uint8 RGB.
py::array_t<uint8_t> ColorToNumpy(const cv::Mat& bgr);
/// A colour image (H, W, 3) uint8 RGB of the camera's size as OpenCV's BGR; ValueError
/// otherwise.
cv::Mat ColorFromNumpy(const py::array& a, const perception::Camera& camera);
/// A depth image (H, W) uint16 (the camera's depth units) of the camera's size, copied;
/// ValueError otherwise.
cv::Mat DepthFromNumpy(const py::array& a, const perception::Camera& camera);
/// Gripper positions [(x, y, z)] (None: none); NaN is allowed (a gripper out of view).
std::vector<Eigen::Vector3d> Grippers(const py::object& grippers);

/// (N, 3) float32 array: a copy of `p`, or `p`'s own buffer when it is moved in.
py::array_t<float> FromPoints(const Points& p);
py::array_t<float> FromPoints(Points&& p);

/// (F, 2, 3) float64 array of per-frame hand motions or positions.
py::array_t<double> FromHandRows(const std::vector<std::array<Eigen::Vector3d, 2>>& rows);

/// A sequence's arrays: positions (F, 1024, 3), grasped (F, 2), hands (F, 2, 3), motions
/// (F, 2, 3), table (F, 2); with `manipulations`, also manipulations (K, 6) and spans (K, 2).
/// The arrays take over the sequence's buffers (no copy).
py::dict SequenceDict(Sequence&& s, bool manipulations);

}  // namespace refold::python
