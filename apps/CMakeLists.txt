# Every apps/cmd_*.cpp registers one subcommand. The deep-RL ones (train,
# sweep) link libtorch and MuJoCo, whose start-up costs ~1 s, so they form
# their own executable taskgeo-rl beside taskgeo; taskgeo lists them and
# hands their command lines over (rl_handover.cpp).
file(GLOB TASKGEO_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
set(TASKGEO_RL_COMMANDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_train.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cmd_sweep.cpp)
list(REMOVE_ITEM TASKGEO_COMMANDS ${TASKGEO_RL_COMMANDS})

add_executable(taskgeo main.cpp env_options.cpp rl_handover.cpp ${TASKGEO_COMMANDS})
# Only the shared libraries it calls: every one loaded costs start-up time.
target_link_options(taskgeo PRIVATE -Wl,--as-needed)
target_link_libraries(taskgeo PRIVATE taskgeo::geometry CLI11::CLI11 nlohmann_json::nlohmann_json taskgeo_warnings)
foreach(layer solvers curricula rl)
  if(TARGET taskgeo_${layer})
    target_link_libraries(taskgeo PRIVATE taskgeo::${layer})
  endif()
endforeach()
install(TARGETS taskgeo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(TARGET taskgeo_asac)
  add_executable(taskgeo-rl main.cpp ${TASKGEO_RL_COMMANDS})
  target_link_libraries(taskgeo-rl PRIVATE taskgeo::asac CLI11::CLI11 nlohmann_json::nlohmann_json taskgeo_warnings)
  install(TARGETS taskgeo-rl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # `taskgeo train` needs it beside taskgeo, in the build tree too.
  add_dependencies(taskgeo taskgeo-rl)
endif()
