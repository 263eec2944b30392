# taskgeo::rl: temperature schedulers (MEW and baselines) and the tabular
# annealing experiments; no neural-network dependency.
file(GLOB TASKGEO_RL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(TASKGEO_RL_SOURCES)
  taskgeo_add_layer(rl SOURCES ${TASKGEO_RL_SOURCES}
    PUBLIC_DEPS taskgeo::geometry
    PRIVATE_DEPS PkgConfig::FFTW3 nlohmann_json::nlohmann_json)
  if(TARGET taskgeo_curricula)
    target_link_libraries(taskgeo_rl PUBLIC taskgeo::curricula)
  endif()
endif()
# taskgeo::asac: MuJoCo environments and average-reward SAC (libtorch).
if(TASKGEO_BUILD_RL AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/asac/CMakeLists.txt)
  add_subdirectory(asac)
endif()
