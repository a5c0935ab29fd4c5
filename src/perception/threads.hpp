// Internal: the OpenMP thread count of a perception stage.
#pragma once

#ifdef _OPENMP
#include <omp.h>
#endif

namespace graspeval::perception::internal {

/// `requested` when positive, else OpenMP's default (1 without OpenMP).
inline int Threads(int requested) {
#ifdef _OPENMP
  return requested > 0 ? requested : omp_get_max_threads();
#else
  (void)requested;
  return 1;
#endif
}

}  // namespace graspeval::perception::internal
