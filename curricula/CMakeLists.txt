# taskgeo::curricula: schedules through task space, agent relaxation models
# and their exact regret on tabular MDPs (definitions §4). Every src/*.cpp is part of
# the layer, so adding a component touches no build file.
file(GLOB TASKGEO_CURRICULA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# Ceres refines the regret-optimal schedule off the lattice.
find_package(Ceres REQUIRED)
taskgeo_add_layer(curricula SOURCES ${TASKGEO_CURRICULA_SOURCES} PUBLIC_DEPS taskgeo::geometry taskgeo::solvers
  PRIVATE_DEPS Ceres::ceres)
