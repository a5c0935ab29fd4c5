// Solve() allocates only the vectors of its Result: the count of heap
// allocations is the same whatever the number of interior-point iterations.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

#include "graspeval/socp/solver.hpp"
#include "socp/socp_test_util.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define GRASPEVAL_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GRASPEVAL_COUNT_MALLOC 0
#endif
#endif
#ifndef GRASPEVAL_COUNT_MALLOC
#define GRASPEVAL_COUNT_MALLOC 1
#endif

#if GRASPEVAL_COUNT_MALLOC
namespace {
std::atomic<long> g_mallocs{0};
}
extern "C" void* __libc_malloc(size_t);
extern "C" void* malloc(size_t size) {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif

namespace graspeval::socp {
namespace {

#if GRASPEVAL_COUNT_MALLOC
// Solves `problem` at the default and at a loose tolerance (fewer iterations)
// and checks that both solves allocate the same few blocks.
void ExpectAllocationsIndependentOfIterations(const Problem& problem, const Settings& settings) {
  Solver solver(settings);
  solver.Setup(problem);
  long counts[2];
  int iterations[2];
  for (int run = 0; run < 2; ++run) {
    // A second run with a looser tolerance takes fewer iterations.
    if (run == 1) {
      Settings loose = settings;
      loose.tol_feas = loose.tol_gap_abs = loose.tol_gap_rel = 1e-3;
      solver = Solver(loose);
      solver.Setup(problem);
    }
    const long before = g_mallocs.load();
    const Result r = solver.Solve();
    counts[run] = g_mallocs.load() - before;
    iterations[run] = r.iterations;
    EXPECT_TRUE(r.status == Status::kSolved) << ToString(r.status);
  }
  EXPECT_NE(iterations[0], iterations[1]);
  EXPECT_EQ(counts[0], counts[1]) << "allocations depend on the iteration count";
  EXPECT_GE(counts[0], 1);  // the Result vectors: shows the counter is live
  EXPECT_LE(counts[0], 4);  // x, y, z, s of the Result
}
#endif

TEST(Solve, AllocatesOnlyTheResult) {
#if !GRASPEVAL_COUNT_MALLOC
  GTEST_SKIP() << "allocation counting is disabled under AddressSanitizer";
#else
  auto k = test::MakeKnownProblem(30, 6, Cones{10, {3, 4, 5, 40}}, 9);
  Settings settings;
  settings.dense_cone_max_size = 8;  // the 40-cone takes the sparse expansion
  ExpectAllocationsIndependentOfIterations(k.problem, settings);
#endif
}

// Small cones only: a short step there takes the centrality corrector (this
// seed does), which must not allocate either.
TEST(Solve, CentralityCorrectorAllocatesNothing) {
#if !GRASPEVAL_COUNT_MALLOC
  GTEST_SKIP() << "allocation counting is disabled under AddressSanitizer";
#else
  auto k = test::MakeKnownProblem(30, 6, Cones{10, {3, 4, 5, 3, 3}}, 5);
  ExpectAllocationsIndependentOfIterations(k.problem, Settings{});
#endif
}

}  // namespace
}  // namespace graspeval::socp
