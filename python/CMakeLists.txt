# The `taskgeo` Python module (pybind11), for the Python interpreter
# Python_EXECUTABLE (default /usr/bin/python3, the system Python whose NumPy
# the module is used with). Built into <build>/python, so that
#   PYTHONPATH=<build>/python python3 -c "import taskgeo"
# works without installing; installed into TASKGEO_PYTHON_INSTALL_DIR.
pybind11_add_module(taskgeo_python NO_EXTRAS
  src/module.cpp src/common.cpp src/bind_mdp.cpp src/bind_geometry.cpp src/bind_solvers.cpp src/bind_curricula.cpp
  src/bind_rl.cpp)
target_link_libraries(taskgeo_python PRIVATE taskgeo::geometry taskgeo::solvers taskgeo::curricula taskgeo::rl
  taskgeo_warnings)
set_target_properties(taskgeo_python PROPERTIES OUTPUT_NAME taskgeo
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
install(TARGETS taskgeo_python LIBRARY DESTINATION ${TASKGEO_PYTHON_INSTALL_DIR})
