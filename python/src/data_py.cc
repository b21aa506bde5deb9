// refold datasets in Python: a dataset directory's splits, sequences and frames as arrays.

#include <pybind11/stl.h>

#include "convert.h"
#include "data/store.h"

namespace refold::python {

void AddData(py::module_& m) {
  py::class_<data::Dataset>(
      m, "Dataset",
      "A dataset directory made by `refold generate` (docs/data-format.md), read "
      "lazily: parts are opened as sequences are asked for.")
      .def(py::init([](const std::string& dir) {
             RequireExists(dir, "dataset directory");
             return std::make_unique<data::Dataset>(dir);
           }),
           py::arg("dir"))
      .def("__len__", &data::Dataset::sequences)
      .def_property_readonly(
          "meta",
          [](const data::Dataset& d) {
            return py::module_::import("json").attr("loads")(d.meta().dump());
          },
          "meta.json: generator options, simulator and material, splits")
      .def("split", &data::Dataset::Split, py::arg("name"),
           "Sequence ids of 'train', 'val', 'test' or 'all'.")
      .def(
          "sequence",
          [](const data::Dataset& d, int seq) {
            Sequence s;
            {
              py::gil_scoped_release release;
              s = d.ReadSequence(seq);
            }
            return SequenceDict(std::move(s), true);
          },
          py::arg("seq"),
          "Sequence `seq` whole: positions (F, 1024, 3), grasped, hands, motions, table, and "
          "manipulations (K, 6) with their first and last frames, spans (K, 2).")
      .def(
          "frame",
          [](const data::Dataset& d, int seq, int frame) {
            return FromPoints(d.Frame(seq, frame));
          },
          py::arg("seq"), py::arg("frame"), "One frame's mesh (1024, 3) without reading the rest.");
}

}  // namespace refold::python
