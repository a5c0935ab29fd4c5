# Tests of graspeval::pipeline.
graspeval_add_test(pipeline_sampling_test SOURCES sampling_test.cpp LIBS graspeval::pipeline)
graspeval_add_test(pipeline_evaluator_test SOURCES evaluator_test.cpp LIBS graspeval::pipeline)
graspeval_add_test(pipeline_cli_test SOURCES cli_rank_test.cpp LIBS nlohmann_json::nlohmann_json graspeval::pipeline)
graspeval_add_test(pipeline_realdata_test SOURCES realdata_test.cpp LIBS graspeval_cli_lib LABELS realdata TIMEOUT 600)
graspeval_add_test(pipeline_single_view_test SOURCES single_view_test.cpp LIBS graspeval::pipeline)
