// Internal: the LZF codec of PCD binary_compressed data.
#pragma once

#include <cstddef>
#include <cstdint>

namespace graspeval::perception {

/// Decompresses LZF data into exactly `output_size` bytes. Throws
/// std::invalid_argument when the input is corrupt or does not decompress to
/// exactly that size.
void LzfDecompress(const std::uint8_t* input, std::size_t input_size, std::uint8_t* output,
                   std::size_t output_size);

}  // namespace graspeval::perception
