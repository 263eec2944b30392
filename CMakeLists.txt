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

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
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
  target_link_libraries(taskgeo_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS} taskgeo_warnings)
  install(TARGETS taskgeo_${name} EXPORT taskgeoTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(core)
add_subdirectory(mdp)
add_subdirectory(geometry)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/solvers/CMakeLists.txt)
  add_subdirectory(solvers)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/curricula/CMakeLists.txt)
  add_subdirectory(curricula)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/rl/CMakeLists.txt)
  add_subdirectory(rl)
endif()
add_subdirectory(apps)
if(TASKGEO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TASKGEO_BUILD_BENCH)
  add_subdirectory(bench)
endif()

install(TARGETS taskgeo_warnings EXPORT taskgeoTargets)
install(EXPORT taskgeoTargets NAMESPACE taskgeo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/taskgeo)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/taskgeoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/taskgeoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/taskgeo)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/taskgeoConfig.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/taskgeo)
