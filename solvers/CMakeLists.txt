find_package(Ceres REQUIRED)
find_package(SUNDIALS REQUIRED COMPONENTS arkode cvodes nvecserial sunlinsoldense sunmatrixdense)
find_package(NLopt REQUIRED)
find_package(Boost REQUIRED COMPONENTS graph)

taskgeo_add_layer(solvers
  SOURCES src/common.cpp src/discrete_energy.cpp src/distance_map.cpp src/lattice.cpp src/pipeline.cpp src/registry.cpp src/relaxation.cpp src/shooting.cpp
    src/spectral.cpp
  PUBLIC_DEPS taskgeo::geometry
  PRIVATE_DEPS Ceres::ceres SUNDIALS::arkode_shared SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
    SUNDIALS::sunlinsoldense_shared SUNDIALS::sunmatrixdense_shared NLopt::nlopt Boost::graph)
