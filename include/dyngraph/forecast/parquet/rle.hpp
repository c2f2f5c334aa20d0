#pragma once
/// \file
/// Parquet's RLE / bit-packed hybrid encoding (definition levels, dictionary indices, RLE booleans).
///
/// A stream is a sequence of runs, each starting with a ULEB128 header h. h & 1 == 0: an RLE run of h >> 1
/// copies of one value stored little endian in ceil(bit_width / 8) bytes. h & 1 == 1: a bit-packed run of
/// (h >> 1) groups of 8 values, bit_width bits each, packed least significant bit first.
/// Thread safety: free functions without shared state.

#include <cstdint>
#include <string>
#include <string_view>

#include "dyngraph/forecast/parquet/codec.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::parquet {

/// Bits needed to store values 0..max_value (0 for max_value == 0).
inline int bit_width_for(std::uint64_t max_value) {
  int w = 0;
  while (max_value > 0) {
    ++w;
    max_value >>= 1;
  }
  return w;
}

/// Decodes exactly `count` values from `data` into out[0..count) (assigns). Values past `count` in the last
/// bit-packed group are ignored. Returns the number of bytes consumed. Throws InputError (ctx, with `what`
/// naming the stream) when the data ends early, a header is malformed or bit_width is outside 0..32.
DYNGRAPH_DECL std::size_t decode_rle_hybrid(std::string_view data, int bit_width, std::size_t count, std::uint32_t* out,
                                     const PageContext& ctx, const char* what)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (bit_width < 0 || bit_width > 32)
    ctx.fail(std::string(what) + ": bit width " + std::to_string(bit_width) + " is outside 0..32");
  const auto* p = reinterpret_cast<const std::uint8_t*>(data.data());
  const std::size_t size = data.size();
  std::size_t pos = 0, done = 0;
  const std::size_t value_bytes = static_cast<std::size_t>((bit_width + 7) / 8);
  const std::uint64_t mask = bit_width == 32 ? 0xffffffffULL : ((std::uint64_t{1} << bit_width) - 1);
  auto ran_out = [&] {
    ctx.fail(std::string(what) + ": RLE/bit-packed data ends after " + std::to_string(done) + " of " +
             std::to_string(count) + " values");
  };
  while (done < count) {
    std::uint64_t header = 0;
    for (int shift = 0;; shift += 7) {
      if (pos >= size || shift > 63) ran_out();
      const std::uint8_t b = p[pos++];
      header |= static_cast<std::uint64_t>(b & 0x7f) << shift;
      if (!(b & 0x80)) break;
    }
    if ((header & 1) == 0) {
      const std::uint64_t run = header >> 1;
      if (run == 0) ctx.fail(std::string(what) + ": RLE run of length 0");
      if (size - pos < value_bytes) ran_out();
      std::uint64_t v = 0;
      for (std::size_t i = 0; i < value_bytes; ++i) v |= static_cast<std::uint64_t>(p[pos + i]) << (8 * i);
      pos += value_bytes;
      if (v > mask) ctx.fail(std::string(what) + ": RLE value " + std::to_string(v) + " exceeds the bit width");
      const std::size_t n = run < count - done ? static_cast<std::size_t>(run) : count - done;
      for (std::size_t i = 0; i < n; ++i) out[done + i] = static_cast<std::uint32_t>(v);
      done += n;
    } else {
      const std::uint64_t groups = header >> 1;
      if (groups == 0) ctx.fail(std::string(what) + ": bit-packed run of 0 groups");
      const std::size_t left_values = count - done;
      const std::size_t n = groups >= (left_values + 7) / 8 ? left_values : static_cast<std::size_t>(groups * 8);
      const std::size_t need = (n * static_cast<std::size_t>(bit_width) + 7) / 8;
      if (size - pos < need) ran_out();
      const std::uint8_t* q = p + pos;
      std::uint64_t buffer = 0;
      int buffered = 0;
      std::size_t byte = 0;
      for (std::size_t i = 0; i < n; ++i) {
        while (buffered < bit_width) {
          buffer |= static_cast<std::uint64_t>(q[byte++]) << buffered;
          buffered += 8;
        }
        out[done + i] = static_cast<std::uint32_t>(buffer & mask);
        buffer >>= bit_width;
        buffered -= bit_width;
      }
      // Skip the whole run (all of its groups), or what is left of the data when the run is the last one.
      const std::size_t left_bytes = size - pos;
      const bool whole_run_present = bit_width == 0 || groups <= left_bytes / static_cast<std::size_t>(bit_width);
      pos += whole_run_present ? static_cast<std::size_t>(groups) * static_cast<std::size_t>(bit_width) : left_bytes;
      done += n;
    }
  }
  return pos;
}
#else
;
#endif

/// Appends the RLE / bit-packed hybrid encoding of values[0..n) to `out` (accumulates). Runs of 8 or more
/// equal values become RLE runs, the rest bit-packed groups of 8 (the final group zero-padded).
DYNGRAPH_DECL void encode_rle_hybrid(const std::uint32_t* values, std::size_t n, int bit_width, std::string& out)
#if DYNGRAPH_FUNCTION_BODIES
{
  auto put_varint = [&](std::uint64_t v) {
    while (v >= 0x80) {
      out.push_back(static_cast<char>((v & 0x7f) | 0x80));
      v >>= 7;
    }
    out.push_back(static_cast<char>(v));
  };
  // Length of the run of equal values starting at i, counting no further than `cap`.
  auto run_length = [&](std::size_t i, std::size_t cap) {
    std::size_t j = i + 1;
    while (j < n && j - i < cap && values[j] == values[i]) ++j;
    return j - i;
  };
  const std::size_t value_bytes = static_cast<std::size_t>((bit_width + 7) / 8);
  std::size_t i = 0;
  while (i < n) {
    const std::size_t r = run_length(i, n);
    if (r >= 8) {
      put_varint(static_cast<std::uint64_t>(r) << 1);
      for (std::size_t b = 0; b < value_bytes; ++b) out.push_back(static_cast<char>((values[i] >> (8 * b)) & 0xff));
      i += r;
      continue;
    }
    std::size_t groups = 0, j = i;
    do {
      j += 8;
      ++groups;
    } while (j < n && run_length(j, 8) < 8);
    put_varint((static_cast<std::uint64_t>(groups) << 1) | 1);
    std::uint64_t buffer = 0;
    int buffered = 0;
    for (std::size_t k = i; k < i + groups * 8; ++k) {
      const std::uint64_t v = k < n ? values[k] : 0;
      buffer |= v << buffered;
      buffered += bit_width;
      while (buffered >= 8) {
        out.push_back(static_cast<char>(buffer & 0xff));
        buffer >>= 8;
        buffered -= 8;
      }
    }
    i = j < n ? j : n;
  }
}
#else
;
#endif

}  // namespace dyngraph::forecast::parquet
