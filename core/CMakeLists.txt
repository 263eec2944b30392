find_package(ZLIB REQUIRED)
taskgeo_add_layer(core
  SOURCES src/blas.cpp src/checksum.cpp src/error.cpp src/files.cpp src/npy.cpp src/progress.cpp src/parse.cpp src/shard.cpp
    src/resources.cpp src/interrupt.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS ${CMAKE_DL_LIBS} ZLIB::ZLIB)
