#include "convert.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include <opencv2/imgproc.hpp>

namespace refold::python {
namespace {

std::string ShapeText(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s << (k ? ", " : "") << a.shape(k);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

template <typename T>
void RequireFinite(const T* v, py::ssize_t n, const std::string& what) {
  for (py::ssize_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) throw py::value_error(what + " has a non-finite value");
  }
}

}  // namespace

py::array CheckedArray(const py::handle& a, const std::string& what) {
  py::array any = py::array::ensure(a);
  if (!any) throw py::value_error(what + " must be a NumPy array (or a nested list of numbers)");
  const char kind = any.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::value_error(what + " must hold real numbers, not dtype " +
                          py::str(any.dtype()).cast<std::string>());
  }
  return any;
}

py::array_t<float, py::array::c_style> FloatArray(const py::handle& a, const std::string& what) {
  return py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(CheckedArray(a, what));
}

py::array_t<double, py::array::c_style> DoubleArray(const py::handle& a, const std::string& what) {
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(CheckedArray(a, what));
}

Eigen::VectorXd ToValues(const py::handle& a, const std::string& what, int n, bool finite) {
  auto f = DoubleArray(a, what);
  if (f.size() != n) {
    throw py::value_error(what + " must have " + std::to_string(n) + " values, not " +
                          std::to_string(f.size()));
  }
  if (finite) RequireFinite(f.data(), n, what);
  return Eigen::Map<const Eigen::VectorXd>(f.data(), n);
}

void RequireExists(const std::string& path, const std::string& what) {
  if (!std::filesystem::exists(path)) {
    PyErr_SetString(PyExc_FileNotFoundError, (path + ": no such " + what).c_str());
    throw py::error_already_set();
  }
}

Points ToPoints(const py::handle& a, const std::string& what, bool mesh) {
  auto f = FloatArray(a, what);
  const bool grid = f.ndim() == 3 && f.shape(0) == kGrid && f.shape(1) == kGrid && f.shape(2) == 3;
  const bool rows = f.ndim() == 2 && f.shape(1) == 3 && (!mesh || f.shape(0) == kVertices);
  if (!grid && !rows) {
    throw py::value_error(what + " must have shape " +
                          (mesh ? std::string("(1024, 3) or (32, 32, 3)") : std::string("(N, 3)")) +
                          ", not " + ShapeText(f));
  }
  const py::ssize_t n = grid ? kVertices : f.shape(0);
  RequireFinite(f.data(), 3 * n, what);
  Points p(n, 3);
  std::copy(f.data(), f.data() + 3 * n, p.data());
  return p;
}

std::vector<std::array<Eigen::Vector3d, 2>> ToHandMotions(const py::handle& a,
                                                          const std::string& what) {
  auto f = DoubleArray(a, what);
  const bool two = f.ndim() == 3 && f.shape(1) == 2 && f.shape(2) == 3;
  const bool one = f.ndim() == 2 && f.shape(1) == 3;
  if (!two && !one) {
    throw py::value_error(what + " must have shape (F, 2, 3) or (F, 3), not " + ShapeText(f));
  }
  RequireFinite(f.data(), f.size(), what);
  std::vector<std::array<Eigen::Vector3d, 2>> rows(f.shape(0));
  const double* v = f.data();
  for (auto& r : rows) {
    for (int h = 0; h < (two ? 2 : 1); ++h, v += 3) r[h] = Eigen::Vector3d(v[0], v[1], v[2]);
    if (one) r[1].setZero();
  }
  return rows;
}

py::array_t<float> FromPoints(const Points& p) { return FromPoints(Points(p)); }

py::array_t<float> FromPoints(Points&& p) {
  const py::ssize_t n = p.rows();
  return Adopt<float>(std::move(p), {n, py::ssize_t{3}}, [](Points& q) { return q.data(); });
}

py::array_t<double> FromHandRows(const std::vector<std::array<Eigen::Vector3d, 2>>& rows) {
  py::array_t<double> out({static_cast<py::ssize_t>(rows.size()), py::ssize_t{2}, py::ssize_t{3}});
  double* v = out.mutable_data();
  for (const auto& r : rows) {
    for (int h = 0; h < 2; ++h) {
      for (int k = 0; k < 3; ++k) *v++ = r[h][k];
    }
  }
  return out;
}

// A vector of numbers (or of fixed-size rows of them) as an array of `shape`, without a copy.
template <typename T, typename Row>
py::array_t<T> Frames(std::vector<Row>&& v, std::vector<py::ssize_t> shape) {
  return Adopt<T>(std::move(v), shape,
                  [](std::vector<Row>& w) { return reinterpret_cast<T*>(w.data()); });
}

py::dict SequenceDict(Sequence&& s, bool manipulations) {
  const py::ssize_t f = s.frames(), k = s.manipulation_count();
  py::dict d;
  if (!s.positions.empty()) d["positions"] = Frames<float>(std::move(s.positions), {f, kVertices, 3});
  d["grasped"] = Frames<int16_t>(std::move(s.grasped), {f, 2});
  d["hands"] = Frames<float>(std::move(s.hands), {f, 2, 3});
  d["motions"] = Frames<float>(std::move(s.motions), {f, 2, 3});
  d["table"] = Frames<float>(std::move(s.table), {f, 2});
  if (manipulations) {
    d["manipulations"] = Frames<float>(std::move(s.manipulations), {k, 6});
    d["spans"] = Frames<int32_t>(std::move(s.spans), {k, 2});
  }
  return d;
}

py::array_t<uint8_t> ColorToNumpy(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return ImageToNumpy<uint8_t>(rgb);
}

cv::Mat ColorFromNumpy(const py::array& a, const perception::Camera& camera) {
  auto c = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!c || c.ndim() != 3 || c.shape(2) != 3 || c.shape(0) != camera.height ||
      c.shape(1) != camera.width) {
    throw py::value_error("color must be a uint8 RGB image of shape (" + std::to_string(camera.height) +
                          ", " + std::to_string(camera.width) + ", 3), the camera's size");
  }
  cv::Mat rgb(camera.height, camera.width, CV_8UC3, const_cast<uint8_t*>(c.data())), bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

cv::Mat DepthFromNumpy(const py::array& a, const perception::Camera& camera) {
  if (a.dtype().kind() != 'u' || a.itemsize() != 2) {
    throw py::value_error("depth must be a uint16 image in the camera's depth units");
  }
  auto d = py::array_t<uint16_t, py::array::c_style>::ensure(a);
  if (d.ndim() != 2 || d.shape(0) != camera.height || d.shape(1) != camera.width) {
    throw py::value_error("depth must have shape (" + std::to_string(camera.height) + ", " +
                          std::to_string(camera.width) + "), the camera's size");
  }
  return cv::Mat(camera.height, camera.width, CV_16UC1, const_cast<uint16_t*>(d.data())).clone();
}

std::vector<Eigen::Vector3d> Grippers(const py::object& grippers) {
  std::vector<Eigen::Vector3d> out;
  if (grippers.is_none()) return out;
  for (const py::handle& g : grippers) {
    out.push_back(ToValues(g, "gripper", 3, false));  // NaN: a gripper out of view
  }
  return out;
}

}  // namespace refold::python
