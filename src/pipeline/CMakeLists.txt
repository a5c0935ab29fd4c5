graspeval_add_library(pipeline
  SOURCES
    scenes.cpp
    sampling.cpp
    contour_normals.cpp
    prepare.cpp
    results.cpp
    evaluator.cpp
    pictures.cpp
  PUBLIC graspeval::core graspeval::perception graspeval::collision Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(graspeval_pipeline SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
if(OpenMP_CXX_FOUND)
  target_link_libraries(graspeval_pipeline PRIVATE OpenMP::OpenMP_CXX)
endif()
