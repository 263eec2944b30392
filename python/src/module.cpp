// The `taskgeo` Python module: a thin layer over the C++ library. Every
// computation is the library's; this layer converts NumPy arrays, builds
// options from keywords, releases the GIL around long calls and turns
// taskgeo::Error into taskgeo.Error (a ValueError) with the same message.
#include "common.h"
#include "taskgeo/core/error.h"
#include "taskgeo_build_info.h"

namespace {

// taskgeo.build_info(): how this module was built (python/build_info.h.in).
pybind11::dict BuildInfo() {
  namespace py = pybind11;
  namespace build = taskgeo::python::build;
  py::dict dependencies;
  for (const auto& [name, version] : build::kDependencies)
    if (*version != '\0') dependencies[name] = version;
  py::dict info;
  info["version"] = build::kVersion;
  info["compiler"] = build::kCompiler;
  info["build_type"] = build::kBuildType;
  info["rl"] = build::kDeepRl;
  info["mpi"] = build::kMpi;
  info["dependencies"] = dependencies;
  return info;
}

}  // namespace

PYBIND11_MODULE(taskgeo, m) {
  namespace py = pybind11;
  m.doc() = "taskgeo: Riemannian geometry of reinforcement-learning task spaces (C++ library bindings)";
  m.attr("__version__") = taskgeo::python::build::kVersion;
  m.def("build_info", &BuildInfo,
        "How this module was built: {'version', 'compiler', 'build_type', 'rl' (the deep-RL part, "
        "TASKGEO_BUILD_RL), 'mpi' (TASKGEO_WITH_MPI), 'dependencies': {name: version found by CMake}}");
  py::register_exception<taskgeo::Error>(m, "Error", PyExc_ValueError);
  taskgeo::python::BindMdp(m);
  taskgeo::python::BindGeometry(m);
  taskgeo::python::BindSolvers(m);
  taskgeo::python::BindCurricula(m);
  taskgeo::python::BindRl(m);
}
