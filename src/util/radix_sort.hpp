// LSD radix sort of (key, value) pairs, shared by the point indexes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace graspeval::internal {

// Sorts keys (and values with them) by key, 11 bits a pass; passes above
// max_key (the largest key) are skipped. Stable: equal keys keep their order.
inline void RadixSort(std::vector<std::uint64_t>* keys, std::vector<int>* values, std::uint64_t max_key) {
  const std::size_t n = keys->size();
  std::vector<std::uint64_t> k2(n);
  std::vector<int> v2(n);
  for (int shift = 0; shift < 64 && (max_key >> shift) != 0; shift += 11) {
    std::size_t count[2049] = {0};
    for (std::size_t i = 0; i < n; ++i) ++count[(((*keys)[i] >> shift) & 2047) + 1];
    for (int b = 0; b < 2048; ++b) count[b + 1] += count[b];
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t dst = count[((*keys)[i] >> shift) & 2047]++;
      k2[dst] = (*keys)[i];
      v2[dst] = (*values)[i];
    }
    keys->swap(k2);
    values->swap(v2);
  }
}

}  // namespace graspeval::internal
