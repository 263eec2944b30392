# bench/<layer>_<name>.cpp builds bench_<layer>_<name>, linked to taskgeo::<layer>;
# a benchmark whose layer is not built (e.g. asac with TASKGEO_BUILD_RL=OFF) is skipped.
file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${benches})
  get_filename_component(name ${source} NAME_WE)
  string(REGEX REPLACE "_.*" "" layer ${name})
  if(TARGET taskgeo_${layer})
    add_executable(bench_${name} ${source})
    target_link_libraries(bench_${name} PRIVATE taskgeo::${layer} taskgeo_warnings)
  endif()
endforeach()
