taskgeo_add_layer(geometry
  SOURCES src/autocovariance.cpp src/friction.cpp src/metric_field.cpp
    src/metric.cpp src/metric_sampled.cpp src/metric_mdp.cpp src/path.cpp
    src/field_smoothing.cpp
  PUBLIC_DEPS taskgeo::mdp Eigen3::Eigen
  PRIVATE_DEPS PkgConfig::FFTW3 nlohmann_json::nlohmann_json Threads::Threads)
