graspeval_add_library(collision
  SOURCES
    gripper.cpp
    scene.cpp
    geometry.cpp
    $<TARGET_OBJECTS:graspeval_index>
  PUBLIC graspeval::core Eigen3::Eigen
  PRIVATE fcl ${OCTOMAP_LIBRARIES})
target_include_directories(graspeval_collision SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
if(OpenMP_CXX_FOUND)
  target_link_libraries(graspeval_collision PRIVATE OpenMP::OpenMP_CXX)  # the point index
endif()
