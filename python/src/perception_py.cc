// refold's perception in Python: table calibration, cloth segmentation and back-projection,
// voxelization (paper §IV-A; `refold calibrate`, `refold perceive`, `refold voxelize`).

#include <pybind11/stl.h>

#include "convert.h"
#include "core/ply.h"
#include "core/voxel.h"
#include "perception/image_io.h"
#include "perception/calibrate.h"
#include "perception/segment.h"
#include "perception/voxel_input.h"

namespace refold::python {

namespace {

cv::Mat MaskFromNumpy(const py::object& a, const perception::Camera& camera) {
  if (a.is_none()) return cv::Mat();
  auto m = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!m || m.ndim() != 2 || m.shape(0) != camera.height || m.shape(1) != camera.width) {
    throw py::value_error("previous_mask must be a uint8 image of the camera's size");
  }
  return cv::Mat(camera.height, camera.width, CV_8UC1, const_cast<uint8_t*>(m.data())).clone();
}

}  // namespace

// The bindings, one chained statement per class with a docstring per member: as long as the
// API it binds.
void AddPerception(py::module_& m) {
  m.def(
      "read_rgbd",
      [](const std::string& folder) {
        const std::string color = folder + "/color.png", depth = folder + "/depth.png",
                          camera = folder + "/camera.json";
        for (const std::string& f : {color, depth, camera}) RequireExists(f, "file");
        const perception::Camera cam = perception::ReadCameraJson(camera);
        const cv::Mat c = perception::ReadColorPng(color), d = perception::ReadDepthPng(depth);
        perception::CheckRgbd(c, d, cam, color,
                              depth);  // the pair against each other and the camera
        return py::make_tuple(ColorToNumpy(c), ImageToNumpy<uint16_t>(d), cam);
      },
      py::arg("folder"),
      "(color (H, W, 3) uint8 RGB, depth (H, W) uint16, camera) from a folder with color.png, "
      "depth.png and camera.json, as `refold render-rgbd` writes and `refold estimate --color "
      "--depth --camera` reads them.");
  m.def(
      "read_mesh",
      [](const std::string& path) {
        RequireExists(path, "file");
        return FromPoints(ReadGridMeshPly(path));
      },
      py::arg("path"), "A 32x32 grid mesh PLY (world frame, meters) as (1024, 3) float32.");
  m.def(
      "write_mesh",
      [](const std::string& path, const py::handle& mesh) {
        WriteGridMeshPly(path, ToPoints(mesh, "mesh", true));
      },
      py::arg("path"), py::arg("mesh"),
      "Writes a (1024, 3) mesh as the grid PLY (with faces) that the CLI reads and writes.");
  m.def(
      "calibrate",
      [](const py::array& depth, const perception::Camera& prior) {
        prior.Validate();
        const cv::Mat d = DepthFromNumpy(depth, prior);
        py::gil_scoped_release release;
        return perception::CalibrateExtrinsics(prior, perception::FitTablePlane(d, prior));
      },
      py::arg("depth"), py::arg("camera"),
      "`camera` with the extrinsics that put the table plane fitted in `depth` (RANSAC) at "
      "z = 0 (`refold calibrate`).");
  m.def(
      "perceive",
      [](const py::array& color, const py::array& depth, const perception::Camera& camera,
         const py::object& previous_mask, const py::object& grippers) {
        camera.Validate();
        const cv::Mat c = ColorFromNumpy(color, camera), d = DepthFromNumpy(depth, camera);
        const cv::Mat previous = MaskFromNumpy(previous_mask, camera);
        const auto g = Grippers(grippers);
        cv::Mat mask;
        Points points;
        {
          py::gil_scoped_release release;
          mask = perception::SegmentCloth(c, d, camera, perception::SegmentOptions{}, previous, g);
          points =
              perception::BackProjectMask(d, mask, camera, perception::BackProjectOptions{}, g);
        }
        return py::make_tuple(ImageToNumpy<uint8_t>(mask), FromPoints(points));
      },
      py::arg("color"), py::arg("depth"), py::arg("camera"), py::arg("previous_mask") = py::none(),
      py::arg("grippers") = py::none(),
      "(mask (H, W) uint8, 255 = cloth; points (N, 3) world, meters): GrabCut segmentation "
      "(from `previous_mask` when given, grippers and forearms excluded) and back-projection "
      "(`refold perceive`).");
  m.def(
      "voxelize",
      [](const py::handle& points, bool canonical_heading) {
        const perception::VoxelInput v =
            perception::MakeVoxelInput(ToPoints(points, "points", false), canonical_heading);
        py::array_t<uint8_t> grid({kVoxels, kVoxels, kVoxels});
        std::copy(v.grid.data.begin(), v.grid.data.end(), grid.mutable_data());
        py::dict d;
        d["voxels"] = grid;
        d["dropped"] = v.grid.dropped;
        d["centre"] = py::make_tuple(v.frame.centre.x(), v.frame.centre.y());
        d["heading"] = v.heading.angle;
        d["heading_shift"] = py::make_tuple(v.heading.shift.x(), v.heading.shift.y());
        return d;
      },
      py::arg("points"), py::arg("canonical_heading") = false,
      "The VtM input of a world cloud: voxels (32, 32, 32) uint8 (index x, y, z) in the "
      "normalized frame centred on `centre` (world XY), turned by `heading` radians and "
      "re-centred by `heading_shift` (normalized units) with canonical_heading; `dropped` "
      "points fell outside the workspace (`refold voxelize`).");
}

}  // namespace refold::python
