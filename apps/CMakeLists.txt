# Every apps/cmd_*.cpp registers one subcommand. The deep-RL ones (train,
# sweep) link libtorch and MuJoCo, whose start-up costs ~1 s, so they form
# their own executable taskgeo-rl beside taskgeo; taskgeo lists them and
# hands their command lines over (rl_handover.cpp).
file(GLOB TASKGEO_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
set(TASKGEO_RL_COMMANDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_train.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cmd_sweep.cpp)
list(REMOVE_ITEM TASKGEO_COMMANDS ${TASKGEO_RL_COMMANDS})
# A deep-RL subcommand compiled into taskgeo would be empty there (it is
# guarded by TASKGEO_HAVE_ASAC): it belongs in the list above and in rl_handover.cpp.
foreach(source ${TASKGEO_COMMANDS})
  file(STRINGS ${source} guarded REGEX "TASKGEO_HAVE_ASAC")
  if(guarded)
    message(FATAL_ERROR "${source} is a deep-RL subcommand: add it to TASKGEO_RL_COMMANDS in apps/CMakeLists.txt "
                        "and its name to apps/rl_handover.cpp")
  endif()
endforeach()

add_executable(taskgeo main.cpp env_options.cpp rl_handover.cpp ${TASKGEO_COMMANDS})
target_link_libraries(taskgeo PRIVATE taskgeo::rl CLI11::CLI11 nlohmann_json::nlohmann_json taskgeo_warnings)
if(TASKGEO_WITH_MPI)
  target_link_libraries(taskgeo PRIVATE MPI::MPI_CXX)
  target_compile_definitions(taskgeo PRIVATE TASKGEO_HAVE_MPI)
endif()
install(TARGETS taskgeo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(TARGET taskgeo_asac)
  add_executable(taskgeo-rl main.cpp ${TASKGEO_RL_COMMANDS})
  target_link_libraries(taskgeo-rl PRIVATE taskgeo::asac CLI11::CLI11 nlohmann_json::nlohmann_json taskgeo_warnings)
  install(TARGETS taskgeo-rl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # `taskgeo train` needs it beside taskgeo, in the build tree too.
  add_dependencies(taskgeo taskgeo-rl)
endif()
