# graspeval_add_library(<name> SOURCES ... [PUBLIC ...] [PRIVATE ...])
# Defines the shared library graspeval_<name>, its alias graspeval::<name>,
# and registers it for export.
set(GRASPEVAL_EXPORTED_TARGETS "" CACHE INTERNAL "")
function(graspeval_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  set(tgt graspeval_${name})
  add_library(${tgt} SHARED ${ARG_SOURCES})
  add_library(graspeval::${name} ALIAS ${tgt})
  set_target_properties(${tgt} PROPERTIES EXPORT_NAME ${name}
    OUTPUT_NAME graspeval_${name} VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
    INSTALL_RPATH "$ORIGIN")
  target_include_directories(${tgt} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_features(${tgt} PUBLIC cxx_std_17)
  target_link_libraries(${tgt} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE}
    $<BUILD_INTERFACE:graspeval_warnings>)
  set(GRASPEVAL_EXPORTED_TARGETS ${GRASPEVAL_EXPORTED_TARGETS} ${tgt} CACHE INTERNAL "")
endfunction()

# The point index (src/util/point_grid.cpp), compiled once and built into
# every library that searches points (internal: no installed header).
add_library(graspeval_index OBJECT util/point_grid.cpp)
set_target_properties(graspeval_index PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(graspeval_index PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include)
target_compile_features(graspeval_index PRIVATE cxx_std_17)
target_link_libraries(graspeval_index PRIVATE Eigen3::Eigen $<BUILD_INTERFACE:graspeval_warnings>)
if(OpenMP_CXX_FOUND)
  target_link_libraries(graspeval_index PRIVATE OpenMP::OpenMP_CXX)
endif()

add_subdirectory(socp)        # graspeval::socp        Eigen + SuiteSparse only
add_subdirectory(mechanics)   # graspeval::core        mechanics (contacts, grasp matrix, metrics)
add_subdirectory(perception)  # graspeval::perception  readers, preprocessing, normals (PCL, OpenCV)
add_subdirectory(collision)   # graspeval::collision   grippers, contact search (FCL)
add_subdirectory(pipeline)    # graspeval::pipeline    sampling, evaluation, ranking
add_subdirectory(report)      # graspeval_report       result JSON for the CLI and Python (internal, static)

# The umbrella target.
add_library(graspeval_graspeval INTERFACE)
add_library(graspeval::graspeval ALIAS graspeval_graspeval)
set_target_properties(graspeval_graspeval PROPERTIES EXPORT_NAME graspeval)
target_link_libraries(graspeval_graspeval INTERFACE
  graspeval::socp graspeval::core graspeval::perception graspeval::collision graspeval::pipeline)
set(GRASPEVAL_EXPORTED_TARGETS ${GRASPEVAL_EXPORTED_TARGETS} graspeval_graspeval CACHE INTERNAL "")
