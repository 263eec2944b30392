# The `taskgeo` Python module (pybind11), for the Python interpreter
# Python_EXECUTABLE (default /usr/bin/python3, the system Python whose NumPy
# the module is used with). Built into <build>/python, so that
#   PYTHONPATH=<build>/python python3 -c "import taskgeo"
# works without installing; installed into TASKGEO_PYTHON_INSTALL_DIR, and
# packaged as a wheel by `pip install .` (pyproject.toml, python/pep517_backend.py).
pybind11_add_module(taskgeo_python NO_EXTRAS
  src/module.cpp src/common.cpp src/bind_mdp.cpp src/bind_geometry.cpp src/bind_solvers.cpp src/bind_curricula.cpp
  src/bind_rl.cpp)
target_link_libraries(taskgeo_python PRIVATE taskgeo::geometry taskgeo::solvers taskgeo::curricula taskgeo::rl
  taskgeo_warnings)
set_target_properties(taskgeo_python PROPERTIES OUTPUT_NAME taskgeo
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
install(TARGETS taskgeo_python LIBRARY DESTINATION ${TASKGEO_PYTHON_INSTALL_DIR})

# taskgeo.__version__ and taskgeo.build_info(): the project version, the
# compiler and the versions of the dependencies this build found (asked
# again here: the layers find them in their own directory scopes), and
# whether the deep-RL part (TASKGEO_BUILD_RL) and MPI were configured.
find_package(Ceres QUIET)
find_package(SUNDIALS QUIET)
find_package(NLopt QUIET)
find_package(Boost QUIET COMPONENTS graph)
find_package(ZLIB QUIET)
set(TASKGEO_TORCH_VERSION "")
set(TASKGEO_MUJOCO_VERSION "")
if(TASKGEO_BUILD_RL)
  find_package(Torch QUIET)
  find_package(mujoco QUIET)
  set(TASKGEO_TORCH_VERSION "${Torch_VERSION}")
  set(TASKGEO_MUJOCO_VERSION "${mujoco_VERSION}")
endif()
set(TASKGEO_MPI_VERSION "")
if(TASKGEO_WITH_MPI)
  # The implementation's own line (`mpirun (Open MPI) 4.1.4`), else the standard's version.
  set(TASKGEO_MPI_VERSION "MPI ${MPI_CXX_VERSION}")
  if(MPIEXEC_EXECUTABLE)
    execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE mpiexec_version ERROR_QUIET
      RESULT_VARIABLE mpiexec_failed)
    string(REGEX MATCH "^[^\n]+" mpiexec_version "${mpiexec_version}")
    if(NOT mpiexec_failed AND mpiexec_version)
      set(TASKGEO_MPI_VERSION "${mpiexec_version}")
    endif()
  endif()
endif()
foreach(flag TASKGEO_BUILD_RL TASKGEO_WITH_MPI)
  if(${flag})
    set(${flag}_VALUE true)
  else()
    set(${flag}_VALUE false)
  endif()
endforeach()
configure_file(build_info.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/taskgeo_build_info.h @ONLY)
target_include_directories(taskgeo_python PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# The version alone, for the wheel's metadata (python/pep517_backend.py).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/VERSION "${PROJECT_VERSION}\n")
