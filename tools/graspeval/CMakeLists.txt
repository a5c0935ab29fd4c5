# The command-line tool. Its parsing code is a static library so that tests
# can exercise it directly.
add_library(graspeval_cli_lib STATIC
  cmd_socp.cpp
  cmd_score.cpp
  cmd_normals.cpp
  cmd_evaluate.cpp
  cmd_rank.cpp
  batch.cpp
  gripper_json.cpp
  pipeline_io.cpp)
target_include_directories(graspeval_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${PROJECT_SOURCE_DIR}/src)  # src/util (header-only helpers)
target_link_libraries(graspeval_cli_lib
  PUBLIC graspeval::graspeval graspeval_report CLI11::CLI11 nlohmann_json::nlohmann_json
  PRIVATE graspeval_warnings)

add_executable(graspeval_cli main.cpp)
set_target_properties(graspeval_cli PROPERTIES OUTPUT_NAME graspeval
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(graspeval_cli PRIVATE graspeval_cli_lib graspeval_warnings)
target_include_directories(graspeval_cli PRIVATE ${PROJECT_SOURCE_DIR}/src)
