graspeval_add_library(socp
  SOURCES
    solver.cpp
    dense_solver.cpp
    interior_point.cpp
    iterates.cpp
    cones.cpp
    kkt.cpp
    problem_data.cpp
    ldl.cpp
    cbf.cpp
  PUBLIC Eigen3::Eigen
  PRIVATE graspeval_deps::suitesparse)
