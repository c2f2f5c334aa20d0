#pragma once
/// \file
/// Page compression codecs: UNCOMPRESSED, SNAPPY (libsnappy, raw snappy blocks), GZIP (zlib; gzip or zlib
/// streams are accepted on read, gzip is written) and ZSTD (libzstd frames). Other codecs throw
/// UnsupportedError naming the column and the codec.
///
/// Decompression never allocates more than the page header's uncompressed size, which must not exceed what
/// the compressed bytes can expand to (max_decompressed_size), and the output must have exactly that size; where the compressed data states its size (snappy, gzip trailer, zstd frame header),
/// a mismatch is reported before allocating. Thread safety: free functions without shared state.

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include <snappy.h>
#include <zlib.h>
#include <zstd.h>

#include "dyngraph/forecast/parquet/metadata.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast::parquet {

/// Where a page is, for error messages: file, absolute byte offset of the compressed payload, column name.
struct PageContext {
  std::string file;
  std::uint64_t offset = 0;
  std::string column;

  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(file, InputError::Location::at_byte(offset), "column '" + column + "'", problem);
  }
  [[noreturn]] void unsupported(const std::string& problem) const {
    throw UnsupportedError(file, InputError::Location::at_byte(offset), "column '" + column + "'", problem);
  }
};

/// True for the codecs this library reads and writes.
inline bool is_supported(Codec c) {
  return c == Codec::Uncompressed || c == Codec::Snappy || c == Codec::Gzip || c == Codec::Zstd;
}

/// The most bytes `compressed_size` bytes of `codec` data can decompress to: deflate reaches at most 1032:1,
/// snappy 22:1 (a 3-byte copy of 64 bytes), zstd 32768:1 (a 4-byte RLE block of 128 KiB). A page header that
/// claims more is corrupt; checking it first keeps the allocation bounded by the input.
DYNGRAPH_DECL std::uint64_t max_decompressed_size(Codec codec, std::size_t compressed_size)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::uint64_t n = compressed_size;
  switch (codec) {
    case Codec::Snappy: return 22 * n + 32;
    case Codec::Gzip: return 1032 * n + 64;
    case Codec::Zstd: return 32768 * (n / 4 + 1);
    default: return n;
  }
}
#else
;
#endif

/// Decompresses `src` into `out` (assigns; out.size() == expected_size afterwards).
/// Throws InputError (ctx) when the data is corrupt or its size differs from expected_size, and
/// UnsupportedError for a codec outside is_supported().
DYNGRAPH_DECL void decompress(Codec codec, std::string_view src, std::size_t expected_size, std::string& out,
                       const PageContext& ctx)
#if DYNGRAPH_FUNCTION_BODIES
{
  auto size_mismatch = [&](std::size_t got) {
    ctx.fail(to_string(codec) + " page decompresses to " + std::to_string(got) + " bytes, header says " +
             std::to_string(expected_size));
  };
  if (is_supported(codec) && expected_size > max_decompressed_size(codec, src.size()))
    ctx.fail("uncompressed page size " + std::to_string(expected_size) + " is more than " + std::to_string(src.size()) +
             " bytes of " + to_string(codec) + " data can hold (at most " +
             std::to_string(max_decompressed_size(codec, src.size())) + ")");
  switch (codec) {
    case Codec::Uncompressed:
      if (src.size() != expected_size) size_mismatch(src.size());
      out.assign(src);
      return;
    case Codec::Snappy: {
      std::size_t n = 0;
      if (!snappy::GetUncompressedLength(src.data(), src.size(), &n) ||
          !snappy::IsValidCompressedBuffer(src.data(), src.size()))
        ctx.fail("SNAPPY decompression failed: corrupt snappy block");
      if (n != expected_size) size_mismatch(n);
      out.resize(n);
      if (!snappy::RawUncompress(src.data(), src.size(), out.data()))
        ctx.fail("SNAPPY decompression failed: corrupt snappy block");
      return;
    }
    case Codec::Gzip: {
      // A gzip member ends with its size mod 2^32: check it before allocating (zlib streams have no size).
      if (src.size() >= 18 && static_cast<unsigned char>(src[0]) == 0x1f && static_cast<unsigned char>(src[1]) == 0x8b) {
        std::uint32_t isize;
        std::memcpy(&isize, src.data() + src.size() - 4, 4);
        if (isize != static_cast<std::uint32_t>(expected_size)) size_mismatch(isize);
      }
      out.resize(expected_size);
      z_stream z{};
      if (inflateInit2(&z, 15 + 32) != Z_OK) ctx.fail("GZIP decompression failed: inflateInit2");
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(src.data()));
      z.avail_in = static_cast<uInt>(src.size());
      z.next_out = reinterpret_cast<Bytef*>(out.data());
      z.avail_out = static_cast<uInt>(expected_size);
      const int rc = inflate(&z, Z_FINISH);
      const std::size_t got = expected_size - z.avail_out;
      const std::string msg = z.msg ? z.msg : "truncated or corrupt stream";
      inflateEnd(&z);
      if (rc != Z_STREAM_END) {
        if (z.avail_out == 0)
          ctx.fail("GZIP page decompresses to more than the header's " + std::to_string(expected_size) + " bytes");
        ctx.fail("GZIP decompression failed: " + msg);
      }
      if (got != expected_size) size_mismatch(got);
      return;
    }
    case Codec::Zstd: {
      const unsigned long long claimed = ZSTD_getFrameContentSize(src.data(), src.size());
      if (claimed == ZSTD_CONTENTSIZE_ERROR) ctx.fail("ZSTD decompression failed: not a zstd frame");
      if (claimed != ZSTD_CONTENTSIZE_UNKNOWN && claimed != expected_size) size_mismatch(static_cast<std::size_t>(claimed));
      out.resize(expected_size);
      const std::size_t got = ZSTD_decompress(out.data(), expected_size, src.data(), src.size());
      if (ZSTD_isError(got)) ctx.fail(std::string("ZSTD decompression failed: ") + ZSTD_getErrorName(got));
      if (got != expected_size) size_mismatch(got);
      return;
    }
    default: ctx.unsupported("compression codec " + to_string(codec) + " is not supported");
  }
}
#else
;
#endif

/// Compresses `src` with `codec` (returns the compressed bytes). Throws Error for an unsupported codec.
DYNGRAPH_DECL std::string compress(Codec codec, std::string_view src)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (codec) {
    case Codec::Uncompressed: return std::string(src);
    case Codec::Snappy: {
      std::string out;
      snappy::Compress(src.data(), src.size(), &out);
      return out;
    }
    case Codec::Gzip: {
      z_stream z{};
      if (deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        throw Error("parquet: deflateInit2 failed");
      std::string out(deflateBound(&z, static_cast<uLong>(src.size())) + 32, '\0');
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(src.data()));
      z.avail_in = static_cast<uInt>(src.size());
      z.next_out = reinterpret_cast<Bytef*>(out.data());
      z.avail_out = static_cast<uInt>(out.size());
      const int rc = deflate(&z, Z_FINISH);
      const std::size_t n = out.size() - z.avail_out;
      deflateEnd(&z);
      if (rc != Z_STREAM_END) throw Error("parquet: gzip compression failed");
      out.resize(n);
      return out;
    }
    case Codec::Zstd: {
      std::string out(ZSTD_compressBound(src.size()), '\0');
      const std::size_t n = ZSTD_compress(out.data(), out.size(), src.data(), src.size(), 3);
      if (ZSTD_isError(n)) throw Error(std::string("parquet: zstd compression failed: ") + ZSTD_getErrorName(n));
      out.resize(n);
      return out;
    }
    default: throw Error("parquet: cannot compress with codec " + to_string(codec));
  }
}
#else
;
#endif

}  // namespace dyngraph::forecast::parquet
