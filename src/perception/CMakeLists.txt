graspeval_add_library(perception
  SOURCES
    completion.cpp
    depth.cpp
    file_util.cpp
    $<TARGET_OBJECTS:graspeval_index>
    image_io.cpp
    normals.cpp
    npy_io.cpp
    pcd_io.cpp
    ply_io.cpp
    preprocess.cpp
    sampling.cpp
    silhouette.cpp
    text_io.cpp
  PUBLIC graspeval::core Eigen3::Eigen
  PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES} Qhull::qhull_r PNG::PNG TIFF::TIFF OpenEXR::OpenEXR nlohmann_json::nlohmann_json)
# PCL only for the shape completion's sample consensus (completion.cpp); Qhull for its convex hull.
target_include_directories(graspeval_perception SYSTEM PRIVATE
  ${PCL_COMMON_INCLUDE_DIRS} ${PCL_SAMPLE_CONSENSUS_INCLUDE_DIRS})
target_compile_definitions(graspeval_perception PRIVATE ${PCL_DEFINITIONS})
if(OpenMP_CXX_FOUND)
  target_link_libraries(graspeval_perception PRIVATE OpenMP::OpenMP_CXX)
endif()
