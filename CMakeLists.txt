cmake_minimum_required(VERSION 3.20)
project(taskgeo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TASKGEO_BUILD_RL "Build the deep-RL module (libtorch + MuJoCo)" ON)
option(TASKGEO_BUILD_TESTS "Build the test suite" ON)
option(TASKGEO_BUILD_BENCH "Build the benchmark programs" ON)

# The Python module is built for one interpreter: /usr/bin/python3 (the
# system Python, with Debian's NumPy) unless Python_EXECUTABLE says otherwise,
# not whichever python3 comes first on PATH.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the taskgeo module is built for")
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(Python_FOUND AND pybind11_FOUND)
  set(TASKGEO_PYTHON_DEFAULT ON)
else()
  set(TASKGEO_PYTHON_DEFAULT OFF)
endif()
option(TASKGEO_BUILD_PYTHON "Build the Python module (pybind11); on when pybind11 and Python are found"
  ${TASKGEO_PYTHON_DEFAULT})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
# MPI (Debian's OpenMPI): `mpirun -np K taskgeo metric-field` splits the
# field's chunks across the ranks (docs/cluster.md). Only the taskgeo
# executable links it; without it, --shard I/N does the same through files.
if(NOT DEFINED TASKGEO_WITH_MPI OR TASKGEO_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON CACHE BOOL "The C API only (no deprecated MPI C++ bindings)")
  find_package(MPI QUIET COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  set(TASKGEO_MPI_DEFAULT ON)
else()
  set(TASKGEO_MPI_DEFAULT OFF)
endif()
option(TASKGEO_WITH_MPI "Distribute metric fields over MPI ranks; on when MPI is found" ${TASKGEO_MPI_DEFAULT})
if(TASKGEO_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "TASKGEO_WITH_MPI needs an MPI implementation (libopenmpi-dev), or -DTASKGEO_WITH_MPI=OFF")
endif()
message(STATUS "taskgeo: MPI ${TASKGEO_WITH_MPI}")
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

# Warnings on and clean for our own targets.
add_library(taskgeo_warnings INTERFACE)
target_compile_options(taskgeo_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)

include(GNUInstallDirs)

# One function so every layer is declared alike: sources in src/, public
# headers in include/taskgeo/<layer>/, an alias taskgeo::<layer>.
function(taskgeo_add_layer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(taskgeo_${name} ${ARG_SOURCES})
  add_library(taskgeo::${name} ALIAS taskgeo_${name})
  set_target_properties(taskgeo_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(taskgeo_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # The warnings are ours alone: not part of the installed interface.
  target_link_libraries(taskgeo_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
    $<BUILD_INTERFACE:taskgeo_warnings>)
  install(TARGETS taskgeo_${name} EXPORT taskgeoTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(core)
add_subdirectory(mdp)
add_subdirectory(geometry)
add_subdirectory(solvers)
add_subdirectory(curricula)
add_subdirectory(rl)
add_subdirectory(apps)
if(TASKGEO_BUILD_PYTHON)
  if(NOT Python_FOUND OR NOT pybind11_FOUND)
    message(FATAL_ERROR "TASKGEO_BUILD_PYTHON needs pybind11 (pybind11-dev) and Python development files "
                        "(python3-dev) for ${Python_EXECUTABLE}")
  endif()
  # Where `cmake --install` puts the module: a directory the interpreter
  # searches for prefix /usr (lib/python3/dist-packages) and /usr/local
  # (lib/python3.X/dist-packages) on Debian; for any other prefix, add it
  # to PYTHONPATH.
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(python_dir lib/python3/dist-packages)
  else()
    set(python_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages)
  endif()
  set(TASKGEO_PYTHON_INSTALL_DIR ${python_dir} CACHE STRING
    "Install directory of the Python module, relative to the prefix")
  add_subdirectory(python)
endif()
if(TASKGEO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TASKGEO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The CMake package: find_package(taskgeo 0.1) gives taskgeo::<layer>.
set(TASKGEO_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/taskgeo)
install(EXPORT taskgeoTargets NAMESPACE taskgeo:: DESTINATION ${TASKGEO_CMAKE_DIR})
include(CMakePackageConfigHelpers)
if(TARGET taskgeo_asac)
  set(TASKGEO_PACKAGE_HAS_ASAC ON)
else()
  set(TASKGEO_PACKAGE_HAS_ASAC OFF)
endif()
configure_package_config_file(cmake/taskgeoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/taskgeoConfig.cmake
  INSTALL_DESTINATION ${TASKGEO_CMAKE_DIR})
# 0.x: a minor version may break the interface, so only 0.1.* satisfies 0.1.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/taskgeoConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/taskgeoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/taskgeoConfigVersion.cmake
  DESTINATION ${TASKGEO_CMAKE_DIR})
