#pragma once
/// \file
/// A parquet reader for flat tables, written for this project (no Arrow dependency).
///
/// Supported: REQUIRED and OPTIONAL leaf columns under the root (nested or repeated columns throw
/// UnsupportedError naming the column); physical types BOOLEAN, INT32, INT64, FLOAT, DOUBLE, BYTE_ARRAY and
/// FIXED_LEN_BYTE_ARRAY (INT96 is unsupported); any number of row groups; data pages v1 and v2 and dictionary
/// pages; PLAIN, PLAIN_DICTIONARY and RLE_DICTIONARY values (and RLE booleans); RLE definition levels; codecs UNCOMPRESSED,
/// SNAPPY, GZIP and ZSTD. Anything else throws UnsupportedError naming the column and the codec or encoding.
///
/// Every offset and length in the file is checked before use: a truncated or corrupt file throws InputError
/// naming the file, the byte offset (of the footer, page header or page payload) and, where known, the column.
/// Thread safety: the functions share no state; concurrent calls on different inputs are safe.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "dyngraph/forecast/parquet/codec.hpp"
#include "dyngraph/forecast/parquet/metadata.hpp"
#include "dyngraph/forecast/parquet/rle.hpp"
#include "dyngraph/forecast/parquet/table.hpp"
#include "dyngraph/forecast/parquet/thrift.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/input_file.hpp"

namespace dyngraph::forecast::parquet {

struct ReadOptions {
  /// Columns to read, by name (empty: all). The table keeps schema order. An unknown name throws InputError.
  std::vector<std::string> columns;
  /// Files claiming more rows throw InputError (a guard against corrupt row counts).
  Index max_rows = Index{1} << 27;
  /// The decoded table may hold at most this many values (rows x selected columns) per byte of the file, or
  /// min_cell_budget values if that is more: a count the file claims never sizes memory beyond a multiple of
  /// its own size (an RLE run of a few bytes can claim 2^27 values). Raise it for extremely compressed tables.
  std::int64_t max_cells_per_byte = 64;
  std::int64_t min_cell_budget = std::int64_t{1} << 20;
  /// Pages claiming a larger uncompressed size throw InputError.
  std::int64_t max_page_bytes = std::int64_t{1} << 30;
};

namespace detail {

inline std::uint32_t load_u32(const char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

/// Appends `n` PLAIN-encoded values of `type` from `data` to `out`. Returns the bytes consumed.
template <class T>
std::size_t decode_plain(std::string_view data, PhysicalType type, std::int32_t type_length,
                         std::optional<std::int32_t> converted_type, std::size_t n, std::vector<T>& out,
                         const PageContext& ctx) {
  auto too_short = [&](std::size_t need) {
    ctx.fail("PLAIN " + to_string(type) + " data of " + std::to_string(data.size()) + " bytes is too short for " +
             std::to_string(n) + " values (needs " + std::to_string(need) + ")");
  };
  auto fixed_width = [&](std::size_t w) {
    if (n > data.size() / w) too_short(n * w);
    return n * w;
  };
  const char* p = data.data();
  if constexpr (std::is_same_v<T, bool>) {
    if (type != PhysicalType::Boolean) ctx.fail("internal: BOOLEAN decoder on " + to_string(type));
    const std::size_t need = (n + 7) / 8;
    if (need > data.size()) too_short(need);
    for (std::size_t i = 0; i < n; ++i) out.push_back(((static_cast<unsigned char>(p[i / 8]) >> (i % 8)) & 1) != 0);
    return need;
  } else if constexpr (std::is_same_v<T, std::int64_t>) {
    if (type == PhysicalType::Int32) {
      const std::size_t used = fixed_width(4);
      // UINT_8/16/32 (converted types 11..13) are zero-extended, INT_* and plain INT32 sign-extended.
      const bool is_unsigned = converted_type && *converted_type >= 11 && *converted_type <= 13;
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint32_t u = load_u32(p + 4 * i);
        out.push_back(is_unsigned ? static_cast<std::int64_t>(u) : static_cast<std::int64_t>(static_cast<std::int32_t>(u)));
      }
      return used;
    }
    const std::size_t used = fixed_width(8);
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t v;
      std::memcpy(&v, p + 8 * i, 8);
      out.push_back(v);
    }
    return used;
  } else if constexpr (std::is_same_v<T, double>) {
    if (type == PhysicalType::Float) {
      const std::size_t used = fixed_width(4);
      for (std::size_t i = 0; i < n; ++i) {
        float f;
        std::memcpy(&f, p + 4 * i, 4);
        out.push_back(static_cast<double>(f));
      }
      return used;
    }
    const std::size_t used = fixed_width(8);
    for (std::size_t i = 0; i < n; ++i) {
      double d;
      std::memcpy(&d, p + 8 * i, 8);
      out.push_back(d);
    }
    return used;
  } else {
    if (type == PhysicalType::FixedLenByteArray) {
      if (type_length <= 0) ctx.fail("FIXED_LEN_BYTE_ARRAY with type_length " + std::to_string(type_length));
      const std::size_t w = static_cast<std::size_t>(type_length);
      const std::size_t used = fixed_width(w);
      for (std::size_t i = 0; i < n; ++i) out.emplace_back(p + w * i, w);
      return used;
    }
    // BYTE_ARRAY: a 4-byte little-endian length, then the bytes. Each value takes at least 4 bytes.
    if (n > data.size() / 4) too_short(4 * n);
    std::size_t pos = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (data.size() - pos < 4) too_short(pos + 4);
      const std::uint32_t len = load_u32(p + pos);
      pos += 4;
      if (len > data.size() - pos)
        ctx.fail("BYTE_ARRAY value " + std::to_string(i) + " of " + std::to_string(len) + " bytes runs past the page end");
      out.emplace_back(p + pos, len);
      pos += len;
    }
    return pos;
  }
}

/// Every byte of a page section must be consumed: leftovers mean the header, the encoding or the column's
/// repetition does not describe the bytes (e.g. definition levels read as values after a flipped OPTIONAL).
[[noreturn]] inline void unused_bytes(const PageContext& ctx, const char* section, std::size_t left) {
  ctx.fail(std::string(section) + ": " + std::to_string(left) +
           " bytes left unused after decoding the page's values (the header or encoding does not match the data)");
}

/// fastparquet ends every PLAIN data page with 8 zero bytes (the real AV2 files have them); that is the only
/// leftover a page may have.
inline bool is_writer_padding(std::string_view rest) {
  return rest.size() <= 8 && rest.find_first_not_of('\0') == std::string_view::npos;
}

/// A selected leaf column: its schema element and its position among the leaves (= in a row group's chunks).
struct ColumnPlan {
  const SchemaElement* schema = nullptr;
  std::size_t leaf = 0;
};

/// Reads one column chunk and appends its `num_rows` rows to `col` (valid and values).
template <class T>
void read_chunk(std::string_view file_bytes, std::uint64_t data_end, const std::string& file, const ColumnChunk& chunk,
                std::int64_t num_rows, const ReadOptions& options, Column& col, std::vector<T>& out) {
  PageContext ctx{file, 0, col.name};
  const ColumnMetaData& m = *chunk.meta_data;
  if (!is_supported(m.codec)) ctx.unsupported("compression codec " + to_string(m.codec) + " is not supported");
  std::int64_t start = m.data_page_offset;
  if (m.dictionary_page_offset && *m.dictionary_page_offset > 0 && *m.dictionary_page_offset < start)
    start = *m.dictionary_page_offset;
  if (start < 4 || m.total_compressed_size < 0 || static_cast<std::uint64_t>(start) > data_end ||
      static_cast<std::uint64_t>(m.total_compressed_size) > data_end - static_cast<std::uint64_t>(start)) {
    ctx.offset = start < 0 ? 0 : static_cast<std::uint64_t>(start);
    ctx.fail("column chunk [" + std::to_string(start) + ", +" + std::to_string(m.total_compressed_size) +
             ") lies outside the data region [4, " + std::to_string(data_end) + ")");
  }
  const std::uint64_t end = static_cast<std::uint64_t>(start) + static_cast<std::uint64_t>(m.total_compressed_size);
  const bool optional = col.repetition == Repetition::Optional;

  std::vector<T> dictionary, dense;
  bool have_dictionary = false;
  std::vector<std::uint32_t> levels, indices;
  std::string page;
  std::int64_t rows_done = 0;
  std::uint64_t pos = static_cast<std::uint64_t>(start);
  // Every page of the chunk is read (its bytes must hold pages and nothing else), and together they hold
  // exactly num_rows values: a page past num_rows is an error, not skipped.
  while (pos < end) {
    ThriftReader tr(reinterpret_cast<const std::uint8_t*>(file_bytes.data()) + pos, static_cast<std::size_t>(end - pos),
                    file, pos);
    const PageHeader h = read_page_header(tr);
    const std::uint64_t payload = pos + tr.position();
    ctx.offset = payload;
    if (h.compressed_page_size < 0 || static_cast<std::uint64_t>(h.compressed_page_size) > end - payload)
      ctx.fail("page of " + std::to_string(h.compressed_page_size) + " bytes runs past the end of the column chunk (" +
               std::to_string(end - payload) + " bytes left)");
    if (h.uncompressed_page_size < 0 || h.uncompressed_page_size > options.max_page_bytes)
      ctx.fail("uncompressed page size " + std::to_string(h.uncompressed_page_size) + " is outside 0.." +
               std::to_string(options.max_page_bytes));
    const std::string_view raw = file_bytes.substr(static_cast<std::size_t>(payload), static_cast<std::size_t>(h.compressed_page_size));
    pos = payload + static_cast<std::uint64_t>(h.compressed_page_size);

    if (h.type == PageType::DictionaryPage) {
      if (!h.dictionary_page) ctx.fail("dictionary page without a dictionary_page_header");
      if (have_dictionary || rows_done > 0) ctx.fail("dictionary page after the first page of the chunk");
      const DictionaryPageHeader& d = *h.dictionary_page;
      if (d.encoding != Encoding::Plain && d.encoding != Encoding::PlainDictionary)
        ctx.unsupported("dictionary page encoding " + to_string(d.encoding) + " is not supported");
      if (d.num_values < 0) ctx.fail("dictionary page with " + std::to_string(d.num_values) + " values");
      decompress(m.codec, raw, static_cast<std::size_t>(h.uncompressed_page_size), page, ctx);
      const std::size_t used = decode_plain(page, col.type, col.type_length, col.converted_type,
                                            static_cast<std::size_t>(d.num_values), dictionary, ctx);
      if (used != page.size()) unused_bytes(ctx, "dictionary page", page.size() - used);
      have_dictionary = true;
      continue;
    }
    if (h.type != PageType::DataPage && h.type != PageType::DataPageV2)
      ctx.fail("page of type " + std::to_string(static_cast<int>(h.type)) +
               " (INDEX_PAGE) inside a column chunk, expected data or dictionary pages");

    std::int64_t num_values = 0;
    Encoding encoding = Encoding::Plain;
    std::string_view level_bytes, value_bytes;
    std::optional<std::int64_t> expected_nulls;
    if (h.type == PageType::DataPage) {
      if (!h.data_page) ctx.fail("data page without a data_page_header");
      const DataPageHeader& d = *h.data_page;
      num_values = d.num_values;
      encoding = d.encoding;
      decompress(m.codec, raw, static_cast<std::size_t>(h.uncompressed_page_size), page, ctx);
      std::string_view body = page;
      if (optional) {
        if (d.definition_level_encoding != Encoding::Rle)
          ctx.unsupported("definition level encoding " + to_string(d.definition_level_encoding) + " is not supported");
        if (body.size() < 4) ctx.fail("data page too short for the definition level length");
        const std::uint32_t len = load_u32(body.data());
        if (len > body.size() - 4)
          ctx.fail("definition levels of " + std::to_string(len) + " bytes run past the page end");
        level_bytes = body.substr(4, len);
        body.remove_prefix(4 + static_cast<std::size_t>(len));
      }
      value_bytes = body;
    } else {
      if (!h.data_page_v2) ctx.fail("data page v2 without a data_page_header_v2");
      const DataPageHeaderV2& d = *h.data_page_v2;
      num_values = d.num_values;
      encoding = d.encoding;
      if (d.num_rows != d.num_values) ctx.fail("v2 page with num_rows != num_values in a flat column");
      if (d.repetition_levels_byte_length != 0) ctx.fail("v2 page with repetition levels in a flat column");
      const std::int64_t def_len = d.definition_levels_byte_length;
      if (def_len < 0 || def_len > h.compressed_page_size || def_len > h.uncompressed_page_size)
        ctx.fail("v2 definition levels of " + std::to_string(def_len) + " bytes exceed the page");
      if (!optional && def_len != 0) ctx.fail("v2 page of a REQUIRED column has definition levels");
      level_bytes = raw.substr(0, static_cast<std::size_t>(def_len));
      const std::string_view compressed_values = raw.substr(static_cast<std::size_t>(def_len));
      const std::size_t values_size = static_cast<std::size_t>(h.uncompressed_page_size - def_len);
      decompress(d.is_compressed ? m.codec : Codec::Uncompressed, compressed_values, values_size, page, ctx);
      value_bytes = page;
      expected_nulls = d.num_nulls;
    }
    if (num_values < 0 || num_values > num_rows - rows_done)
      ctx.fail("page of " + std::to_string(num_values) + " values, but only " + std::to_string(num_rows - rows_done) +
               " rows of the row group are left (a page past num_rows)");
    const std::size_t n = static_cast<std::size_t>(num_values);

    // Definition levels (max level 1): 1 = present, 0 = null.
    std::size_t present = n;
    const std::size_t valid_begin = col.valid.size();
    if (optional) {
      levels.resize(n);
      const std::size_t used = decode_rle_hybrid(level_bytes, 1, n, levels.data(), ctx, "definition levels");
      if (used != level_bytes.size()) unused_bytes(ctx, "definition levels", level_bytes.size() - used);
      present = 0;
      for (std::size_t i = 0; i < n; ++i) {
        col.valid.push_back(static_cast<std::uint8_t>(levels[i]));
        present += levels[i];
      }
    } else {
      if (!level_bytes.empty()) ctx.fail("definition levels in a page of a REQUIRED column");
      col.valid.insert(col.valid.end(), n, 1);
    }
    if (expected_nulls && *expected_nulls != static_cast<std::int64_t>(n - present))
      ctx.fail("v2 page header says " + std::to_string(*expected_nulls) + " nulls, the definition levels have " +
               std::to_string(n - present));

    dense.clear();
    if (encoding == Encoding::Plain) {
      const std::size_t used = decode_plain(value_bytes, col.type, col.type_length, col.converted_type, present, dense, ctx);
      if (used != value_bytes.size() && !is_writer_padding(value_bytes.substr(used)))
        unused_bytes(ctx, "PLAIN values", value_bytes.size() - used);
    } else if (encoding == Encoding::PlainDictionary || encoding == Encoding::RleDictionary) {
      if (!have_dictionary) ctx.fail("dictionary-encoded page without a dictionary page");
      if (present == 0 && !value_bytes.empty() && value_bytes.size() != 1)
        unused_bytes(ctx, "dictionary indices", value_bytes.size());
      if (present > 0) {
        if (value_bytes.empty()) ctx.fail("dictionary-encoded page without the index bit width");
        const int width = static_cast<unsigned char>(value_bytes[0]);
        indices.resize(present);
        const std::size_t used =
            decode_rle_hybrid(value_bytes.substr(1), width, present, indices.data(), ctx, "dictionary indices");
        if (used != value_bytes.size() - 1) unused_bytes(ctx, "dictionary indices", value_bytes.size() - 1 - used);
        dense.reserve(present);
        for (std::size_t i = 0; i < present; ++i) {
          if (indices[i] >= dictionary.size())
            ctx.fail("dictionary index " + std::to_string(indices[i]) + " out of range (the dictionary has " +
                     std::to_string(dictionary.size()) + " entries)");
          dense.push_back(dictionary[indices[i]]);
        }
      }
    } else if (encoding == Encoding::Rle && col.type == PhysicalType::Boolean) {
      // RLE booleans (v2 writers): a 4-byte length, then the hybrid encoding at bit width 1.
      if constexpr (std::is_same_v<T, bool>) {
        if (value_bytes.size() < 4) ctx.fail("RLE boolean data too short for its length prefix");
        const std::uint32_t len = load_u32(value_bytes.data());
        if (len > value_bytes.size() - 4)
          ctx.fail("RLE boolean data of " + std::to_string(len) + " bytes runs past the page end");
        if (len != value_bytes.size() - 4) unused_bytes(ctx, "RLE booleans", value_bytes.size() - 4 - len);
        indices.resize(present);
        const std::size_t used = decode_rle_hybrid(value_bytes.substr(4, len), 1, present, indices.data(), ctx, "RLE booleans");
        if (used != len) unused_bytes(ctx, "RLE booleans", len - used);
        for (std::size_t i = 0; i < present; ++i) dense.push_back(indices[i] != 0);
      }
    } else {
      ctx.unsupported("value encoding " + to_string(encoding) + " is not supported");
    }

    // Scatter the present values to their rows; null rows get the default value.
    if (present == n) {
      out.insert(out.end(), std::make_move_iterator(dense.begin()), std::make_move_iterator(dense.end()));
    } else {
      T null_value{};
      if constexpr (std::is_same_v<T, double>) null_value = std::numeric_limits<double>::quiet_NaN();
      std::size_t next = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (col.valid[valid_begin + i])
          out.push_back(std::move(dense[next++]));
        else
          out.push_back(null_value);
      }
    }
    rows_done += num_values;
  }
  if (rows_done != num_rows)
    throw InputError(file, InputError::Location::at_byte(pos), "column '" + col.name + "'",
                     "column chunk ends after " + std::to_string(rows_done) + " of " + std::to_string(num_rows) +
                         " values");
}

}  // namespace detail

/// Decodes the footer of an in-memory parquet file (magic, footer length, FileMetaData).
/// Throws InputError naming `file` and the byte offset on a short file, bad magic, bad length or bad thrift.
DYNGRAPH_DECL FileMetaData read_parquet_metadata(std::string_view bytes, const std::string& file)
#if DYNGRAPH_FUNCTION_BODIES
{
  using detail::magic;
  const std::uint64_t size = bytes.size();
  if (size < 12)
    throw InputError(file, InputError::Location::at_byte(0), "file",
                     "only " + std::to_string(size) + " bytes; a parquet file has at least 12");
  if (bytes.substr(0, 4) != magic)
    throw InputError(file, InputError::Location::at_byte(0), "magic", "expected \"PAR1\" at the start of the file");
  if (bytes.substr(size - 4) == "PARE")
    throw UnsupportedError(file, InputError::Location::at_byte(size - 4), "magic", "encrypted parquet is not supported");
  if (bytes.substr(size - 4) != magic)
    throw InputError(file, InputError::Location::at_byte(size - 4), "magic",
                     "expected \"PAR1\" at the end of the file (truncated file?)");
  const std::uint64_t footer_len = detail::load_u32(bytes.data() + size - 8);
  if (footer_len > size - 12)
    throw InputError(file, InputError::Location::at_byte(size - 8), "footer length",
                     std::to_string(footer_len) + " bytes exceeds the " + std::to_string(size - 12) +
                         " bytes between the magic numbers");
  const std::uint64_t footer_start = size - 8 - footer_len;
  ThriftReader r(reinterpret_cast<const std::uint8_t*>(bytes.data()) + footer_start, static_cast<std::size_t>(footer_len),
                 file, footer_start);
  return read_file_metadata(r);
}
#else
;
#endif

/// Reads the selected columns of an in-memory parquet file into a Table (source = `file`).
DYNGRAPH_DECL Table read_parquet_bytes(std::string_view bytes, const std::string& file, const ReadOptions& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  const FileMetaData meta = read_parquet_metadata(bytes, file);
  const std::uint64_t data_end = bytes.size() - 8 - detail::load_u32(bytes.data() + bytes.size() - 8);
  auto meta_error = [&](const std::string& field, const std::string& problem) {
    throw InputError(file, InputError::Location::at_byte(data_end), field, problem);
  };

  // Flat schema: a root group whose children are all leaves.
  if (meta.schema.empty()) meta_error("FileMetaData.schema", "empty schema");
  const std::size_t num_leaves = meta.schema.size() - 1;
  for (std::size_t i = 1; i < meta.schema.size(); ++i) {
    const SchemaElement& e = meta.schema[i];
    if (e.num_children > 0 || e.repetition == Repetition::Repeated || !e.type)
      throw UnsupportedError(file, InputError::Location::at_byte(data_end), "column '" + e.name + "'",
                             "nested or repeated columns are not supported (flat tables only)");
  }
  if (meta.schema[0].num_children != static_cast<std::int32_t>(num_leaves))
    meta_error("FileMetaData.schema", "root has " + std::to_string(meta.schema[0].num_children) + " children, " +
                                          std::to_string(num_leaves) + " leaves follow");
  if (meta.num_rows < 0 || meta.num_rows > options.max_rows)
    meta_error("FileMetaData.num_rows", std::to_string(meta.num_rows) + " is outside 0.." + std::to_string(options.max_rows));
  std::int64_t rows_in_groups = 0;
  for (const RowGroup& g : meta.row_groups) {
    if (g.num_rows < 0 || g.num_rows > meta.num_rows - rows_in_groups)
      meta_error("RowGroup.num_rows", "row groups hold more rows than the file's " + std::to_string(meta.num_rows));
    rows_in_groups += g.num_rows;
    if (g.columns.size() != num_leaves)
      meta_error("RowGroup.columns", std::to_string(g.columns.size()) + " column chunks, the schema has " +
                                         std::to_string(num_leaves) + " columns");
  }
  if (rows_in_groups != meta.num_rows)
    meta_error("FileMetaData.num_rows", std::to_string(meta.num_rows) + " rows, the row groups hold " +
                                            std::to_string(rows_in_groups));

  std::vector<detail::ColumnPlan> plan;
  for (std::size_t leaf = 0; leaf < num_leaves; ++leaf) {
    const SchemaElement& e = meta.schema[leaf + 1];
    bool wanted = options.columns.empty();
    for (const std::string& name : options.columns) wanted = wanted || name == e.name;
    if (wanted) plan.push_back({&e, leaf});
  }
  for (const std::string& name : options.columns) {
    bool found = false;
    for (const auto& p : plan) found = found || p.schema->name == name;
    if (!found) meta_error("column '" + name + "'", "not in the file's schema");
  }

  const std::int64_t file_bytes = static_cast<std::int64_t>(bytes.size());
  const std::int64_t budget = std::max(options.min_cell_budget,
                                       file_bytes > std::numeric_limits<std::int64_t>::max() / std::max<std::int64_t>(options.max_cells_per_byte, 1)
                                           ? std::numeric_limits<std::int64_t>::max()
                                           : file_bytes * options.max_cells_per_byte);
  const std::int64_t cells = plan.empty() ? 0 : meta.num_rows;  // num_rows <= max_rows (2^27): no overflow below
  if (cells > 0 && static_cast<std::int64_t>(plan.size()) > budget / cells)
    meta_error("FileMetaData.num_rows",
               std::to_string(meta.num_rows) + " rows x " + std::to_string(plan.size()) + " columns exceed the " +
                   std::to_string(budget) + " values a " + std::to_string(file_bytes) +
                   "-byte file may decode to (ReadOptions::max_cells_per_byte " +
                   std::to_string(options.max_cells_per_byte) + ", min_cell_budget " +
                   std::to_string(options.min_cell_budget) + ")");

  Table table;
  table.source = file;
  table.num_rows = meta.num_rows;
  for (const detail::ColumnPlan& p : plan) {
    const SchemaElement& e = *p.schema;
    Column col;
    col.name = e.name;
    col.type = *e.type;
    col.repetition = e.repetition.value_or(Repetition::Required);
    col.converted_type = e.converted_type;
    col.type_length = e.type_length;
    if (col.type == PhysicalType::Int96 || static_cast<std::int32_t>(col.type) < 0 ||
        static_cast<std::int32_t>(col.type) > static_cast<std::int32_t>(PhysicalType::FixedLenByteArray))
      throw UnsupportedError(file, InputError::Location::at_byte(data_end), "column '" + col.name + "'",
                             "physical type " + to_string(col.type) + " is not supported");
    switch (value_kind(col.type)) {
      case 0: col.values = std::vector<bool>{}; break;
      case 1: col.values = std::vector<std::int64_t>{}; break;
      case 2: col.values = std::vector<double>{}; break;
      default: col.values = std::vector<std::string>{}; break;
    }
    col.valid.reserve(static_cast<std::size_t>(meta.num_rows));  // within the cell budget checked above
    for (const RowGroup& g : meta.row_groups) {
      const ColumnChunk& chunk = g.columns[p.leaf];
      if (!chunk.meta_data) meta_error("column '" + col.name + "'", "column chunk without ColumnMetaData");
      if (!chunk.file_path.empty())
        throw UnsupportedError(file, InputError::Location::at_byte(data_end), "column '" + col.name + "'",
                               "column chunk stored in another file (" + chunk.file_path + ")");
      const ColumnMetaData& m = *chunk.meta_data;
      if (m.path_in_schema.size() != 1 || m.path_in_schema[0] != col.name)
        meta_error("column '" + col.name + "'", "column chunk path does not match the schema");
      if (m.type != col.type)
        meta_error("column '" + col.name + "'", "column chunk type " + to_string(m.type) + " differs from the schema's " +
                                                    to_string(col.type));
      if (m.num_values != g.num_rows)
        meta_error("column '" + col.name + "'", "column chunk has " + std::to_string(m.num_values) +
                                                    " values for a row group of " + std::to_string(g.num_rows) + " rows");
      std::visit([&](auto& out) { detail::read_chunk(bytes, data_end, file, chunk, g.num_rows, options, col, out); },
                 col.values);
    }
    table.columns.push_back(std::move(col));
  }
  return table;
}
#else
;
#endif

/// Reads a parquet file from disk (read_input_file: regular files only). Throws InputError if it cannot be
/// read, or as read_parquet_bytes (any other failure, such as std::bad_alloc, also as an InputError naming it).
inline Table read_parquet(const std::filesystem::path& path, const ReadOptions& options = {}) {
  const std::string bytes = read_input_file(path);
  return read_guarded(path.string(), [&] { return read_parquet_bytes(bytes, path.string(), options); });
}

}  // namespace dyngraph::forecast::parquet
