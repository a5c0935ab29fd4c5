configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
graspeval_add_library(core
  SOURCES
    ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
    contact.cpp
    surface.cpp
    grasp_matrix.cpp
    metrics.cpp
    epsilon.cpp
  PUBLIC graspeval::socp Eigen3::Eigen
  PRIVATE Qhull::qhull_r)
