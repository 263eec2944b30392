taskgeo_add_layer(mdp
  SOURCES src/mdp.cpp src/markov_chain.cpp src/maxent.cpp src/maxent_extended.cpp src/builders.cpp src/io.cpp
  PUBLIC_DEPS taskgeo::core Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# MPFR (through Boost.Multiprecision) for the extended-precision MaxEnt
# solve of metastable chains (src/maxent_extended.h); Debian's libmpfr-dev.
find_path(MPFR_INCLUDE_DIR mpfr.h REQUIRED)
find_library(MPFR_LIBRARY mpfr REQUIRED)
find_library(GMP_LIBRARY gmp REQUIRED)
target_include_directories(taskgeo_mdp PRIVATE ${MPFR_INCLUDE_DIR})
target_link_libraries(taskgeo_mdp PRIVATE ${MPFR_LIBRARY} ${GMP_LIBRARY})
