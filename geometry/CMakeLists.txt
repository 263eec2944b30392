taskgeo_add_layer(geometry
  SOURCES src/autocovariance.cpp src/friction.cpp src/metric_field.cpp
  PUBLIC_DEPS taskgeo::mdp Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::FFTW3 nlohmann_json::nlohmann_json Threads::Threads)
