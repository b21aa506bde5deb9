// The `refold` Python module (docs/python.md): the C++ library's stable interfaces with NumPy
// arrays in and out. Errors: refold's InputError and bad options are ValueError with the
// message the CLI prints; a diverged simulation is RuntimeError.

#include <pybind11/pybind11.h>

#include "core/error.h"

namespace refold::python {
namespace py = pybind11;
void AddSim(py::module_& m);
void AddLearned(py::module_& m);
void AddCorrect(py::module_& m);
void AddData(py::module_& m);
void AddPerception(py::module_& m);
void AddTraining(py::module_& m);
}  // namespace refold::python

PYBIND11_MODULE(_refold, m) {
  namespace py = pybind11;
  m.doc() = "refold: cloth simulation, shape estimation and shape prediction for folding";
  m.attr("__version__") = REFOLD_VERSION;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const refold::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  refold::python::AddSim(m);
  refold::python::AddLearned(m);
  refold::python::AddCorrect(m);
  refold::python::AddData(m);
  refold::python::AddPerception(m);
  refold::python::AddTraining(m);
}
