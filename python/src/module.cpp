// The `taskgeo` Python module: a thin layer over the C++ library. Every
// computation is the library's; this layer converts NumPy arrays, builds
// options from keywords, releases the GIL around long calls and turns
// taskgeo::Error into taskgeo.Error (a ValueError) with the same message.
#include "common.h"
#include "taskgeo/core/error.h"

PYBIND11_MODULE(taskgeo, m) {
  namespace py = pybind11;
  m.doc() = "taskgeo: Riemannian geometry of reinforcement-learning task spaces (C++ library bindings)";
  py::register_exception<taskgeo::Error>(m, "Error", PyExc_ValueError);
  taskgeo::python::BindMdp(m);
  taskgeo::python::BindGeometry(m);
  taskgeo::python::BindSolvers(m);
  taskgeo::python::BindCurricula(m);
  taskgeo::python::BindRl(m);
}
