taskgeo_add_layer(mdp
  SOURCES src/mdp.cpp src/markov_chain.cpp src/maxent.cpp src/builders.cpp src/io.cpp
  PUBLIC_DEPS taskgeo::core Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
