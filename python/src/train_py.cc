// refold's training data in Python: the predictor's examples and batches (predict/examples.h)
// and the VtM's synthesized inputs (perception/training_input.h), drawn as `refold train`
// draws them, for training one's own nets on refold's datasets.

#include <pybind11/stl.h>

#include <torch/torch.h>

#include "convert.h"
#include "data/store.h"
#include "estimate/train.h"
#include "predict/examples.h"

namespace refold::python {
namespace {

/// A float32 (or int64) tensor as an array without a copy (the tensor lives as long as it).
template <typename T>
py::array_t<T> TensorToNumpy(torch::Tensor t) {
  t = t.contiguous();
  std::vector<py::ssize_t> shape(t.sizes().begin(), t.sizes().end());
  return Adopt<T>(std::move(t), shape, [](torch::Tensor& u) { return u.data_ptr<T>(); });
}

class PredictorExamples {
 public:
  PredictorExamples(const std::string& dir, const std::string& split, int max_sequences) {
    RequireExists(dir, "dataset directory");
    if (max_sequences < 0) throw py::value_error("max_sequences must be >= 0 (0: all)");
    py::gil_scoped_release release;
    examples_ = predict::LoadExamples(dir, split, max_sequences, false);
  }
  int size() const { return static_cast<int>(examples_.size()); }

  py::dict Get(int i) const {
    const predict::ManipulationExample& e = examples_.at(Index(i));
    py::dict d;
    d["positions"] = TensorToNumpy<float>(e.positions);
    d["motions"] = TensorToNumpy<float>(e.motions);
    d["grasped"] = TensorToNumpy<int64_t>(e.grasped);
    d["sequence"] = e.sequence;
    d["manipulation"] = e.manipulation;
    return d;
  }

  py::dict Batch(const std::vector<int>& indices, uint64_t seed, bool rotate, int max_frames,
                 const py::object& starts) const {
    if (indices.empty()) throw py::value_error("indices must name at least one example");
    if (max_frames < 0) throw py::value_error("max_frames must be >= 0 (0: to the manipulation's end)");
    std::vector<const predict::ManipulationExample*> picked;
    for (int i : indices) picked.push_back(&examples_.at(Index(i)));
    Rng rng(seed);
    predict::Batch b;
    if (starts.is_none()) {
      py::gil_scoped_release release;
      b = predict::MakeBatch(picked, &rng, rotate, max_frames);
    } else {
      const auto s = starts.cast<std::vector<int64_t>>();
      if (s.size() != picked.size()) throw py::value_error("starts must have one frame per index");
      for (size_t k = 0; k < s.size(); ++k) {
        if (s[k] < 0 || s[k] >= picked[k]->steps()) {
          throw py::value_error("starts[" + std::to_string(k) + "] must be in [0, " +
                                std::to_string(picked[k]->steps()) + ") for example " +
                                std::to_string(indices[k]));
        }
      }
      py::gil_scoped_release release;
      b = predict::MakeBatchAt(picked, s, &rng, rotate, max_frames);
    }
    py::dict d;
    d["shape"] = TensorToNumpy<float>(b.shape);
    d["motions"] = TensorToNumpy<float>(b.motions);
    d["target"] = TensorToNumpy<float>(b.target);
    d["mask"] = TensorToNumpy<float>(b.mask);
    return d;
  }

 private:
  size_t Index(int i) const {
    if (i < 0) i += size();
    if (i < 0 || i >= size()) throw py::index_error("example index out of range");
    return static_cast<size_t>(i);
  }
  std::vector<predict::ManipulationExample> examples_;
};

class VtmSamples {
 public:
  VtmSamples(const std::string& dir, const std::string& split, bool first_step_only, int every,
             int max_sequences, const std::string& recipe) {
    RequireExists(dir, "dataset directory");
    if (every < 1) throw py::value_error("every must be >= 1");
    if (recipe == "default") {  // `refold train vtm`'s inputs (docs/estimation.md)
      options_.keep_footprint = true;
      options_.canonical_heading = true;
    } else if (recipe != "paper") {
      throw py::value_error("recipe: expected default or paper, got '" + recipe + "'");
    }
    frames_ = std::make_unique<estimate::DatasetFrames>(
        std::make_shared<const data::Dataset>(dir), split, first_step_only, every, max_sequences);
  }
  long size() const { return frames_->size(); }

  py::dict Truth(long i) const {
    const estimate::TruthFrame t = Get(i);
    py::dict d;
    d["mesh"] = FromPoints(t.mesh);
    py::list grippers;
    for (const Eigen::Vector3d& g : t.grippers) grippers.append(py::make_tuple(g.x(), g.y(), g.z()));
    d["grippers"] = grippers;
    d["sequence"] = t.sequence;
    d["frame"] = t.frame;
    d["first_step"] = t.first_step;
    return d;
  }

  py::dict Sample(long i, uint64_t seed) const {
    const estimate::TruthFrame t = Get(i);
    perception::TrainingInput in;
    {
      py::gil_scoped_release release;
      in = perception::SynthesizeTrainingInput(t.mesh, t.grippers, seed, options_);
    }
    py::dict d;
    d["voxels"] = Adopt<uint8_t>(std::move(in.voxels.data), {kVoxels, kVoxels, kVoxels},
                                 [](std::vector<uint8_t>& v) { return v.data(); });
    d["target"] = FromPoints(std::move(in.target));
    d["input_points"] = FromPoints(std::move(in.input_points));
    d["visible"] = Adopt<uint8_t>(std::move(in.visible), {kVertices},
                                  [](std::vector<uint8_t>& v) { return v.data(); });
    d["mirrored"] = in.mirrored;
    d["rotation_deg"] = in.rotation_deg;
    d["heading"] = in.heading.angle;
    return d;
  }

 private:
  estimate::TruthFrame Get(long i) const {
    if (i < 0) i += size();
    if (i < 0 || i >= size()) throw py::index_error("frame index out of range");
    return frames_->Get(i);
  }
  std::unique_ptr<estimate::DatasetFrames> frames_;
  perception::TrainingInputOptions options_;
};

}  // namespace

void AddTraining(py::module_& m) {
  py::class_<PredictorExamples>(
      m, "PredictorExamples",
      "The predictor's training data (paper §V-C; `refold train predictor`): every manipulation "
      "of a dataset split as an example in its own normalized frame (the cloth's XY box centre at "
      "its first frame at the origin, 1.4 / 0.24 per meter), and batches drawn from them.")
      .def(py::init<const std::string&, const std::string&, int>(), py::arg("dataset"),
           py::arg("split") = "train", py::arg("max_sequences") = 0)
      .def("__len__", &PredictorExamples::size)
      .def("__getitem__", &PredictorExamples::Get, py::arg("i"),
           "positions (n + 1, 1024, 3) and motions (n, 6) normalized, float32; grasped (n + 1, 2) "
           "int64 (-1: none); the sequence and the manipulation's index in it.")
      .def("batch", &PredictorExamples::Batch, py::arg("indices"), py::arg("seed") = 1,
           py::arg("rotate") = true, py::arg("max_frames") = 0, py::arg("starts") = py::none(),
           "A training batch as `refold train predictor` makes one: per example a start frame "
           "(drawn from `seed`, or `starts`), shape (B, 1024, 5) = xyz + grasp flags at the "
           "start, motions (B, T, 6) from it, target (B, T, 1024, 3) the frames after each "
           "motion, mask (B, T) 1 where a target exists (padding 0); with `rotate` each example "
           "turned about z by its own angle.");

  py::class_<VtmSamples>(
      m, "VtmSamples",
      "The VtM's training data (paper §IV-A-4; `refold train vtm`): the frames of a dataset "
      "split and, per frame and seed, the synthesized input (occlusion from an offset camera, "
      "duplicated noisy points, mirroring, rotation, tilt, z-shift) with its target.")
      .def(py::init<const std::string&, const std::string&, bool, int, int, const std::string&>(),
           py::arg("dataset"), py::arg("split") = "train", py::arg("first_step_only") = false,
           py::arg("every") = 1, py::arg("max_sequences") = -1, py::arg("recipe") = "default",
           "recipe: 'default' (canonical heading, the footprint kept under the tilt) or 'paper'.")
      .def("__len__", &VtmSamples::size)
      .def("truth", &VtmSamples::Truth, py::arg("i"),
           "Frame i's mesh (1024, 3) world, meters, the grippers [(x, y, z)] (NaN: not "
           "holding), its sequence, frame and whether it is in the first manipulation.")
      .def("sample", &VtmSamples::Sample, py::arg("i"), py::arg("seed"),
           "Frame i's input for `seed`: voxels (32, 32, 32) uint8, target (1024, 3) in the "
           "input's normalized frame (the loss takes the minimum over its 8 labelings), "
           "input_points (N, 3) the cloud that was voxelized, visible (1024,) uint8, mirrored, "
           "rotation_deg and heading (radians).");
}

}  // namespace refold::python
