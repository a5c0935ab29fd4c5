# Tests of graspeval::socp.
graspeval_add_test(socp_solver_test SOURCES test_solver.cpp LIBS graspeval::socp LABELS unit)
graspeval_add_test(socp_dense_solver_test SOURCES test_dense_solver.cpp LIBS graspeval::socp LABELS unit)
graspeval_add_test(socp_dimacs_test SOURCES test_dimacs.cpp LIBS graspeval::socp LABELS realdata TIMEOUT 600)
graspeval_add_test(socp_cbf_test SOURCES test_cbf.cpp LIBS graspeval::socp LABELS unit)
graspeval_add_test(socp_cli_test SOURCES test_cli_socp.cpp LIBS graspeval::socp nlohmann_json::nlohmann_json LABELS unit)
graspeval_add_test(socp_cvxopt_test SOURCES test_cvxopt_crosscheck.cpp LIBS graspeval::socp LABELS unit)
graspeval_add_test(socp_no_alloc_test SOURCES test_no_alloc.cpp LIBS graspeval::socp LABELS unit)
graspeval_add_test(socp_ldl_test SOURCES test_ldl.cpp LIBS graspeval::socp LABELS unit)
