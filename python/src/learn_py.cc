// refold's simulated camera, shape estimator (VtM) and shape predictor in Python.

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "convert.h"
#include "estimate/camera_frame.h"
#include "estimate/estimator.h"
#include "estimate/refine.h"
#include "estimate/rgbd_pipeline.h"
#include "predict/predictor.h"

namespace refold::python {
namespace {

std::vector<estimate::GripperHint> Hints(const py::object& held) {
  std::vector<estimate::GripperHint> hints;
  if (held.is_none()) return hints;
  for (const py::handle& item : held) {
    auto pair = item.cast<py::tuple>();
    if (pair.size() != 2) throw py::value_error("held must be a list of (vertex, (x, y, z))");
    estimate::GripperHint h;
    h.vertex = pair[0].cast<int>();
    if (h.vertex < 0 || h.vertex >= kVertices) throw py::value_error("held vertex must be in [0, 1023]");
    h.position = ToValues(pair[1], "held position", 3);
    hints.push_back(h);
  }
  return hints;
}

VoxelGrid VoxelsFromNumpy(const py::handle& a) {
  auto v = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!v || v.ndim() != 3 || v.shape(0) != kVoxels || v.shape(1) != kVoxels || v.shape(2) != kVoxels) {
    throw py::value_error("voxels must be a (32, 32, 32) uint8 grid (voxelize's)");
  }
  VoxelGrid g;
  std::transform(v.data(), v.data() + v.size(), g.data.begin(), [](uint8_t x) { return x ? 1 : 0; });
  return g;
}

py::dict EstimateDict(const estimate::Estimate& e) {
  py::dict d;
  d["mesh"] = FromPoints(e.mesh);
  d["mu"] = FromPoints(e.MuWorld());
  d["sigma"] = FromPoints(e.SigmaWorld());
  d["input_points"] = e.input_points;
  d["estimation_ms"] = e.estimation_ms;
  d["refinement_ms"] = e.refinement_ms;
  return d;
}

// The camera, its simulated RGBD frames.
void AddCamera(py::module_& m) {
  py::class_<perception::Camera>(
      m, "Camera",
      "Pinhole RGBD camera: intrinsics (pixels), depth unit (m) and the "
      "camera-to-world pose (4 x 4). Defaults: the simulated Azure Kinect.")
      .def(py::init<>())
      .def_readwrite("width", &perception::Camera::width)
      .def_readwrite("height", &perception::Camera::height)
      .def_readwrite("fx", &perception::Camera::fx)
      .def_readwrite("fy", &perception::Camera::fy)
      .def_readwrite("cx", &perception::Camera::cx)
      .def_readwrite("cy", &perception::Camera::cy)
      .def_readwrite("depth_unit", &perception::Camera::depth_unit)
      .def_property(
          "camera_to_world",
          [](const perception::Camera& c) { return Eigen::Matrix4d(c.camera_to_world.matrix()); },
          [](perception::Camera& c, const Eigen::Matrix4d& t) { c.camera_to_world.matrix() = t; })
      .def("validate", &perception::Camera::Validate, "ValueError naming a field out of range");

  py::class_<estimate::SimulatedCamera>(
      m, "SimulatedCamera",
      "The simulated RGBD sensor of refold's experiments (render-rgbd's scene and noise).")
      .def(py::init<uint64_t>(), py::arg("seed") = 1)
      .def("reset", &estimate::SimulatedCamera::Reset, "A new manipulation: the noise seeds start again.")
      .def(
          "capture",
          [](estimate::SimulatedCamera& cam, const py::handle& mesh, const py::object& grippers) {
            const Points cloth = ToPoints(mesh, "mesh", true);
            const auto g = Grippers(grippers);
            std::shared_ptr<const estimate::CameraFrame> f;
            {
              py::gil_scoped_release release;
              f = cam.Capture(cloth, g);
            }
            return py::make_tuple(ColorToNumpy(f->rgbd.color), ImageToNumpy<uint16_t>(f->rgbd.depth),
                                  f->camera);
          },
          py::arg("mesh"), py::arg("grippers") = py::none(),
          "(color (H, W, 3) uint8 RGB, depth (H, W) uint16 in camera.depth_unit, camera) of the "
          "cloth `mesh` held at `grippers` (list of (x, y, z)).");

}

// Shape estimation: the estimator and the refinement on its own. One chained statement per
// class with a docstring per member: as long as the API it binds.
void AddEstimation(py::module_& m) {
  py::class_<estimate::Estimator>(
      m, "Estimator",
      "Shape estimation (paper §IV): points or an RGBD frame -> VtM net -> tracker and "
      "refinement -> the 32x32 mesh, world frame.")
      .def_static(
          "load",
          [](const std::string& dir) {
            RequireExists(dir, "model folder");
            return estimate::Estimator::Load(dir);
          },
          py::arg("model_dir"), "Loads a VtM model folder (e.g. models/vtm).")
      .def(
          "reset",
          [](estimate::Estimator& e, const py::object& reference) {
            if (reference.is_none()) {
              e.Reset();
            } else {
              e.Reset(ToPoints(reference, "reference", true));
            }
          },
          py::arg("reference") = py::none(),
          "A new sequence; `reference` (1024, 3), e.g. the flat cloth, fixes the labeling.")
      .def(
          "from_points",
          [](estimate::Estimator& e, const py::handle& points, const py::object& held) {
            const Points p = ToPoints(points, "points", false);
            const auto hints = Hints(held);
            py::gil_scoped_release release;
            estimate::Estimate r = e.FromPoints(p, hints);
            py::gil_scoped_acquire acquire;
            return EstimateDict(r);
          },
          py::arg("points"), py::arg("held") = py::none(),
          "One frame from a world point cloud (N, 3), meters; `held`: [(vertex, (x, y, z))] "
          "grasped vertices. Returns mesh, mu (1024, 3), sigma (variances, m^2), timings.")
      .def(
          "from_voxels",
          [](estimate::Estimator& e, const py::handle& voxels, const py::handle& centre,
             double heading, const py::handle& heading_shift, const py::object& held) {
            const VoxelGrid grid = VoxelsFromNumpy(voxels);
            NormFrame frame;
            frame.centre = ToValues(centre, "centre", 2);
            perception::CanonicalHeading h;
            h.angle = heading;
            h.shift = ToValues(heading_shift, "heading_shift", 2).cast<float>();
            if (e.model().config().canonical_heading && h.IsIdentity()) {
              throw py::value_error(
                  "this model reads grids in the canonical heading: pass the grid's heading and "
                  "heading_shift (voxelize(points, canonical_heading=True) gives them)");
            }
            const auto hints = Hints(held);
            py::gil_scoped_release release;
            estimate::Estimate r = e.FromVoxels(grid, frame, hints, h);
            py::gil_scoped_acquire acquire;
            return EstimateDict(r);
          },
          py::arg("voxels"), py::arg("centre") = py::make_tuple(0.0, 0.0), py::arg("heading") = 0.0,
          py::arg("heading_shift") = py::make_tuple(0.0, 0.0), py::arg("held") = py::none(),
          "One frame from a VtM voxel grid (32, 32, 32) in the normalized frame centred on "
          "`centre` (world XY, meters), turned by `heading` and re-centred by `heading_shift` "
          "(voxelize's outputs); then as from_points.")
      .def(
          "from_rgbd",
          [](estimate::Estimator& e, const py::array& color, const py::array& depth,
             const perception::Camera& camera, const py::object& held, const py::object& grippers) {
            camera.Validate();
            const cv::Mat bgr = ColorFromNumpy(color, camera), d = DepthFromNumpy(depth, camera);
            const auto hints = Hints(held);
            const auto g = Grippers(grippers);
            py::gil_scoped_release release;
            estimate::Estimate r = e.FromRgbd(bgr, d, camera, hints, g);
            py::gil_scoped_acquire acquire;
            return EstimateDict(r);
          },
          py::arg("color"), py::arg("depth"), py::arg("camera"), py::arg("held") = py::none(),
          py::arg("grippers") = py::none(),
          "One frame from an RGB image (H, W, 3) uint8 and a depth image (H, W) uint16 "
          "(GrabCut segmentation, back-projection, then as from_points).");

  m.def(
      "refine",
      [](const py::handle& mu, const py::handle& sigma, const py::object& mesh, int max_iterations) {
        estimate::RefineOptions o;
        o.max_iterations = max_iterations;
        o.Validate();
        const Points mu_w = ToPoints(mu, "mu", true), sigma_w = ToPoints(sigma, "sigma", true);
        const Points start_w = mesh.is_none() ? mu_w : ToPoints(mesh, "mesh", true);
        // the normalized frame of mu's XY box: the refinement's units (springs at 1.4/0.24 per m)
        const NormFrame frame{XyBoxCentre(mu_w)};
        estimate::GaussianMesh g{frame.ToNormalized(mu_w), sigma_w * (kNormScale * kNormScale)};
        Points s = frame.ToNormalized(start_w);
        estimate::RefineSummary r;
        {
          py::gil_scoped_release release;
          r = estimate::Refiner(o).Refine(g, &s);
        }
        py::dict d;
        d["mesh"] = FromPoints(frame.ToWorld(s));
        d["iterations"] = r.iterations;
        d["initial_loss"] = r.initial_loss;
        d["final_loss"] = r.final_loss;
        d["converged"] = r.converged;
        return d;
      },
      py::arg("mu"), py::arg("sigma"), py::arg("mesh") = py::none(),
      py::arg("max_iterations") = estimate::RefineOptions{}.max_iterations,
      "The refinement of paper §IV-B on its own: sign descent from `mesh` (default: mu) on the "
      "Gaussian NLL of (mu, sigma) plus the grid's springs and the table, world frame (mu and "
      "mesh in meters, sigma variances in m^2). Returns the refined mesh, the iterations, the "
      "initial and final loss (normalized units) and whether it stabilized.");

}

// Shape prediction.
void AddPrediction(py::module_& m) {
  py::class_<predict::Predictor>(
      m, "Predictor",
      "Shape prediction (paper §V): the encoder-LSTM-decoder from a start mesh and the "
      "remaining hand motions to the shapes they lead to.")
      .def_static(
          "load",
          [](const std::string& dir) {
            RequireExists(dir, "model folder");
            return predict::Predictor::Load(dir);
          },
          py::arg("model_dir"), "Loads a predictor model folder (e.g. models/predictor).")
      .def(
          "predict",
          [](const predict::Predictor& p, const py::handle& mesh, std::array<int, 2> grasped,
             const py::handle& motions, int settle_frames, bool all_frames) {
            const Points start = ToPoints(mesh, "mesh", true);
            const auto rows = ToHandMotions(motions, "motions");
            std::vector<Points> out;
            {
              py::gil_scoped_release release;
              out = p.PredictWorld(start, grasped, rows, settle_frames, all_frames);
            }
            py::array_t<float> a({static_cast<py::ssize_t>(out.size()), py::ssize_t{kVertices}, py::ssize_t{3}});
            for (size_t f = 0; f < out.size(); ++f) {
              std::copy(out[f].data(), out[f].data() + 3 * kVertices, a.mutable_data(f, 0, 0));
            }
            return a;
          },
          py::arg("mesh"), py::arg("grasped"), py::arg("motions"), py::arg("settle_frames") = 40,
          py::arg("all_frames") = false,
          "The world meshes after `motions` (F, 2, 3), meters, from `mesh` with hands holding "
          "`grasped` (vertex or -1 each), then `settle_frames` still frames: (1, 1024, 3), or "
          "every frame with all_frames (`refold predict`).")
      .def(
          "gradient",
          [](const predict::Predictor& p, const py::handle& mesh, std::array<int, 2> grasped,
             const py::handle& motions, const py::handle& goal, int settle_frames) {
            const Points start = ToPoints(mesh, "mesh", true), target = ToPoints(goal, "goal", true);
            const auto rows = ToHandMotions(motions, "motions");
            predict::Predictor::WorldGradient g;
            {
              py::gil_scoped_release release;
              g = p.GradientWorld(start, grasped, rows, settle_frames, target);
            }
            py::dict d;
            d["loss"] = g.loss;
            d["outcome"] = FromPoints(g.outcome);
            d["grad"] = FromHandRows(g.grad);
            return d;
          },
          py::arg("mesh"), py::arg("grasped"), py::arg("motions"), py::arg("goal"),
          py::arg("settle_frames") = 40,
          "The corrector's gradient (paper §VI): loss = the mean squared difference of the "
          "predicted final shape and `goal` in normalized units, its outcome (world) and grad = "
          "d loss / d motions (F, 2, 3), per meter of each frame's hand motion.");
}

}  // namespace

void AddLearned(py::module_& m) {
  AddCamera(m);
  AddEstimation(m);
  AddPrediction(m);
}

}  // namespace refold::python
