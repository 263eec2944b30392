find_package(GTest REQUIRED)
include(GoogleTest)
# One test executable per layer folder: tests/<layer>/*.cpp.
function(taskgeo_add_tests layer)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${layer} ${sources})
  target_link_libraries(test_${layer} PRIVATE ${ARGN} GTest::gtest_main taskgeo_warnings)
  gtest_discover_tests(test_${layer} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
taskgeo_add_tests(core taskgeo::core)
taskgeo_add_tests(mdp taskgeo::mdp)
taskgeo_add_tests(geometry taskgeo::geometry)
taskgeo_add_tests(solvers taskgeo::solvers)
taskgeo_add_tests(curricula taskgeo::curricula)
taskgeo_add_tests(rl taskgeo::rl)
if(TARGET taskgeo_asac)
  taskgeo_add_tests(asac taskgeo::asac)
endif()
# The command line, end to end (exit codes and one-line errors).
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
# train*.sh and sweep.sh exercise `taskgeo train`, which exists only with the
# deep-RL module; mpi.sh runs mpirun, with MPI only (sweep.sh too, given one).
foreach(script ${cli_tests})
  get_filename_component(name ${script} NAME_WE)
  if((name MATCHES "^train" OR name STREQUAL "sweep") AND NOT TARGET taskgeo_asac)
    continue()
  endif()
  if(name STREQUAL "sweep" AND TASKGEO_WITH_MPI)
    add_test(NAME cli.sweep COMMAND bash ${script} $<TARGET_FILE:taskgeo> ${MPIEXEC_EXECUTABLE})
    set_tests_properties(cli.sweep PROPERTIES TIMEOUT 600)
    continue()
  endif()
  # slurm.sh starts a one-node Slurm cluster (root and Debian's slurm packages),
  # skipped with the reason where it cannot; with MPI it also runs part (c).
  if(name STREQUAL "slurm")
    if(TASKGEO_WITH_MPI)
      add_test(NAME cli.slurm COMMAND bash ${script} $<TARGET_FILE:taskgeo> ${MPIEXEC_EXECUTABLE})
    else()
      add_test(NAME cli.slurm COMMAND bash ${script} $<TARGET_FILE:taskgeo>)
    endif()
    set_tests_properties(cli.slurm PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
    continue()
  endif()
  if(name STREQUAL "mpi")
    if(TASKGEO_WITH_MPI)
      add_test(NAME cli.mpi COMMAND bash ${script} $<TARGET_FILE:taskgeo> ${MPIEXEC_EXECUTABLE})
      set_tests_properties(cli.mpi PROPERTIES TIMEOUT 300)
    endif()
    continue()
  endif()
  add_test(NAME cli.${name} COMMAND bash ${script} $<TARGET_FILE:taskgeo>)
endforeach()
# A pytest suite as one CTest test, reported as skipped, not passed, where a
# module it imports is missing (pytest exits 5 when it collects no test,
# which fails here like any non-zero code).
function(taskgeo_add_pytest name directory modules packages environment)
  string(REPLACE ";" ", " imports "${modules}")
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import ${imports}" RESULT_VARIABLE missing OUTPUT_QUIET ERROR_QUIET)
  if(missing)
    add_test(NAME ${name} COMMAND ${Python_EXECUTABLE} -c
      "print('SKIP: one of ${imports} is missing for ${Python_EXECUTABLE} (${packages})'); exit(77)")
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  else()
    add_test(NAME ${name} COMMAND ${Python_EXECUTABLE} -m pytest -p no:cacheprovider -q ${directory})
    set_tests_properties(${name} PROPERTIES TIMEOUT 600 ENVIRONMENT "${environment};PYTHONDONTWRITEBYTECODE=1")
  endif()
endfunction()
# The Python module through pytest, against the CLI's numbers.
if(TARGET taskgeo_python)
  # What test_packaging.py checks __version__ and build_info() against.
  set(configured "TASKGEO_VERSION=${PROJECT_VERSION}"
    "TASKGEO_COMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
    "TASKGEO_BUILD_RL=$<BOOL:${TASKGEO_BUILD_RL}>" "TASKGEO_WITH_MPI=$<BOOL:${TASKGEO_WITH_MPI}>")
  taskgeo_add_pytest(python.pytest ${CMAKE_CURRENT_SOURCE_DIR}/python "pytest;numpy" "python3-pytest, python3-numpy"
    "PYTHONPATH=$<TARGET_FILE_DIR:taskgeo_python>;TASKGEO_CLI=$<TARGET_FILE:taskgeo>;${configured}")
  # `pip install .` into a fresh virtual environment, import, pip show, uninstall. The
  # backend packages the module of this build tree (build-dir: a configured tree is built
  # as it is), so the test costs seconds; the backend's own configuration (README's
  # command, a fresh build-pip/) is the same cmake call the CI build makes.
  add_test(NAME python.pip_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/pip_install.sh ${Python_EXECUTABLE}
    ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${PROJECT_VERSION} $<BOOL:${TASKGEO_BUILD_RL}> $<BOOL:${TASKGEO_WITH_MPI}>)
  set_tests_properties(python.pip_install PROPERTIES TIMEOUT 600)
endif()
# The analysis scripts of docs/results (statistics, the protocol's verdict
# rule) on synthetic runs.
if(Python_EXECUTABLE)
  taskgeo_add_pytest(scripts.pytest ${CMAKE_CURRENT_SOURCE_DIR}/scripts "pytest;numpy;scipy"
    "python3-pytest, python3-scipy" "")
endif()
# The independent reference values the C++ tests compare with (tests/reference/):
# recomputed in mpmath and compared with the committed header; skipped (77)
# where mpmath is missing.
if(Python_EXECUTABLE)
  add_test(NAME reference.values COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/reference/make_reference.py
    --check ${CMAKE_CURRENT_SOURCE_DIR}/reference/reference_values.h)
  set_tests_properties(reference.values PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
# The build without MPI (TASKGEO_WITH_MPI=OFF, or no MPI found): configured only.
add_test(NAME package.without_mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/without_mpi.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(package.without_mpi PROPERTIES TIMEOUT 300)
# The installed CMake package, used by a project outside this tree.
add_test(NAME package.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/install_consumer.sh
  ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(package.consumer PROPERTIES TIMEOUT 600)
