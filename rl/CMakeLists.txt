# taskgeo::rl: temperature schedulers (MEW and baselines) and the tabular
# annealing experiments; no neural-network dependency.
file(GLOB TASKGEO_RL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
taskgeo_add_layer(rl SOURCES ${TASKGEO_RL_SOURCES}
  PUBLIC_DEPS taskgeo::geometry taskgeo::curricula
  PRIVATE_DEPS PkgConfig::FFTW3 nlohmann_json::nlohmann_json)
# taskgeo::asac: MuJoCo environments and average-reward SAC (libtorch).
if(TASKGEO_BUILD_RL)
  add_subdirectory(asac)
endif()
