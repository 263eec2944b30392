taskgeo_add_layer(mdp
  SOURCES src/mdp.cpp src/markov_chain.cpp src/maxent.cpp src/maxent_quad.cpp src/builders.cpp src/io.cpp
  PUBLIC_DEPS taskgeo::core Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# float128 (Boost.Multiprecision over GCC's __float128) for the metastable
# Newton polish; GCC needs its numeric-literal extension for the Q suffix.
set_source_files_properties(src/maxent_quad.cpp PROPERTIES COMPILE_OPTIONS "-fext-numeric-literals")
target_link_libraries(taskgeo_mdp PRIVATE quadmath)
